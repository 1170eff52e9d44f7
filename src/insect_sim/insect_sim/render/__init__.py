"""Drawing a recorded run: the scene from the bag (scene, bag_scene) and its animation (animate)."""
