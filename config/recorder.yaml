# recorder_node settings:
#   ros2 run lg_ros recorder_node --ros-args --params-file config/recorder.yaml -p run_name:=my_run
/**:
  ros__parameters:
    use_sim_time: true          # header-less messages are logged at sim time (/clock)
    run_name: ''                # '' = run-<date>-<time>; the bag is <bags_dir>/<run_name>/
    bags_dir: bags
    output_dir: ''              # explicit bag directory instead of the two above
    topics: ['**', '/clock', '/diagnostics']  # globs; relative ones are in the node namespace
    include_hidden: false       # hidden topics (action internals) are not recorded
    discovery_period: 0.5       # [s]
    flush_interval: 1.0         # [s] a SIGKILL loses at most this much
    drain_idle: 0.5             # [s] on stop, drain until only periodic topics bring messages this long
    drain_timeout: 30.0         # [s] ... at most
    periodic_topics: ['/clock', '/diagnostics']  # tick while any node runs: subscribed volatile, and they do not hold the drain open
    nice: 10                    # CPU niceness added to all its threads: simulators beside it keep their cores
    idle_priority: true         # SCHED_IDLE: its threads never preempt a drop, and catch up on idle cores
