"""Training runs shared by every learned model: checkpoints, resume, loss records."""
