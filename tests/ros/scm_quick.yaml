# A seconds-long SCM run for the end-to-end test: 3^4 coarse cells, no refinement,
# 3 knee points (so 5 published drops: 2 baselines + 3 knee designs).
divisions: 3
levels: 0
knee_k: 3
batch_size: 81
