"""Scenes: what stands on the table (SceneSpec), how scenes are drawn, and how they become models."""
