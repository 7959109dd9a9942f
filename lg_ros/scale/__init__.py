"""Scale-out: one batch of designs evaluated across many simulator nodes, surviving crashes.

`shares` (how a batch is split by measured speed) is pure; `sharded_client` is the rclpy
client that the optimiser uses to reach every live EvaluateDesigns service.
"""
