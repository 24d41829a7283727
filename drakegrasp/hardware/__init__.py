"""The cell's hardware as numbers (no pydrake): the Puma 762's DH table and
kinematics, the nine-axis hand's dimensions and joint ranges, the fingertips,
the table, and where their model files live (:mod:`.package`)."""
