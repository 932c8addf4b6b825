"""Grasp policies and the shared grasp vocabulary (Grasp, GripperSpec)."""
