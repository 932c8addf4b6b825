"""Contact-Score Joint Optimization (method facts 4): contact maps, ContactNet, ScoreNet, refinement."""
