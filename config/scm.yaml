# SCM optimisation of the gear design, the paper's settings (MODEL.md §9-§10, paper §5.2):
# a 10^4 coarse grid, then one refinement by 3 per dimension (a 30^4 grid).
# Run it with: lg optimise --config config/scm.yaml --out bags/optimise
divisions: 10          # coarse cells per dimension of q = [P0, A0, k2, c2]
levels: 1              # subdivision refinements after the coarse pass
subdivide: 3           # children per dimension per refinement
fd_step: 1.0           # difference step in cell widths: the neighbours' centres, free from the cache
fd_scheme: central     # one-sided at the box faces
armijo_beta: 1.0e-4    # Eq. 23
prune: centre          # do not subdivide periodic cells whose centre another centre dominates
max_expansions: 1      # rounds following refined sequences out of the subdivided cells
batch_size: 4096       # cells per evaluation batch (a kill loses at most one, ~2 s of drops)
knee_c: 100            # knee set: Delta = ||r_max - r_min|| / c (paper §4.3)
knee_k: 15             # the smallest ball around r_min holding at least k points
model: flexible        # the paper's improved model
tire_model: hybrid
gear_config: gear.yaml # relative to this file
gas_volume: 6.5e-3     # m^3, V0 during optimisation (Table 3)
polish_budget: 30000   # evaluations for the polish (0: as many as the cell levels, ~80 000)
