# `lg pipeline` (and `make run`): one optimisation run as separate ROS 2 node processes.
# Relative paths are relative to this file. Command-line flags override these keys.
run_name: ''            # '' = run-<date>-<time>; the bag is <bags_dir>/<run_name>/
bags_dir: bags          # relative to the working directory
simulators: 1           # simulator processes; --simulators N splits every batch across N
gear_config: ''         # gear parameters; '' = the packaged gear.yaml
scm_config: ''          # an SCM config file (--scm); '' = the quick settings below
scm:                    # finishes within 10 min on 2 cores; the paper's is `--scm config/scm.yaml`
  divisions: 3          # 3^4 coarse cells (about 3000 drops in all; 4 would be about 10x)
  levels: 1             # one refinement, 3 per dimension, of the candidate cells (9^4 grid)
  subdivide: 3
  knee_k: 15            # knee points published as full drops
params_files: {}        # node -> ROS params file; default config/<node>.yaml
startup_timeout: 300.0  # [s] for the nodes to come up (a fresh install compiles the model)
stop_timeout: 60.0      # [s] per node, after SIGINT, before escalating
