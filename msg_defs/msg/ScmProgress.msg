# Progress of a Simple Cell Mapping run (MODEL.md §9-§10).
std_msgs/Header header             # stamp: time of the report
uint32 level                       # [-] current subdivision level, 0 = coarse grid
uint32 levels                      # [-] number of levels in the run
uint64 cells_done                  # [-] cells mapped so far at this level; in the polish, its drops so far; in "drops", the full drops published so far
uint64 cells_total                 # [-] cells to map at this level; in the polish, its budget of drops; in "drops", the full drops to publish
uint64 evaluations                 # [-] drops simulated so far in the run
uint64 cache_hits                  # [-] evaluations answered from the cache
uint32 pareto_candidates           # [-] periodic (candidate) cells found at the last finished level
float64 elapsed                    # [s] wall time since the run started
string status                      # [-] "running", "waiting for simulators", "done", "failed"
string stage                       # [-] "map" (the cell levels), "polish" (after the last level) or "drops" (publishing the baseline and knee drops)
