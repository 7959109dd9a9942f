# A Pareto set found by SCM, as flat row-major arrays.
std_msgs/Header header             # stamp: time the set was found
uint32 n_points                    # [-] number of Pareto points
uint32 n_variables                 # [-] design variables per point (4: P0, A0, k2, c2)
uint32 n_objectives                # [-] objectives per point (4: F1..F4)
float64[] designs                  # [Pa, m^2, N/m, N*s/m] n_points x n_variables, row-major
float64[] objectives               # [(m/s^2)^2*s, -, Pa, s] n_points x n_objectives, row-major, physical units
float64[] objective_scales         # [same as objectives] n_objectives normalisation scales (baseline values)
bool[] knee                        # [-] n_points flags: true for members of the knee set
