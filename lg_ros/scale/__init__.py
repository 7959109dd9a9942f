"""Scale-out helpers of the optimiser's evaluation client (lg_ros.nodes.evaluation_client).

- `discovery`: every EvaluateDesigns service under a namespace;
- `probation`: a simulator that failed gets work again only once it answers a ping.
"""
