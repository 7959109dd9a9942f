# A small SCM run of the gear (about a minute on 2 cores): for trying the tools and for tests.
# The paper's settings are config/scm.yaml.
divisions: 4           # 4^4 = 256 coarse cells
levels: 1              # one refinement ...
subdivide: 2           # ... by 2 per dimension (an 8^4 grid)
fd_step: 1.0
fd_scheme: central
armijo_beta: 1.0e-4
prune: centre
max_expansions: 0
batch_size: 256
knee_c: 100
knee_k: 15
model: flexible
tire_model: hybrid
gear_config: gear.yaml
gas_volume: 6.5e-3
