"""GraspNet-1Billion AP: judging grasps against the true scene and scoring them."""
