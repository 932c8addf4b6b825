"""Grasp execution: IK and motion, the grasp sequence, and the success predicate (written once)."""
