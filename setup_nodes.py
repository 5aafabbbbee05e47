"""The node executables of gnc_nodes (one home, read by setup.py and scripts/register_ament.py)."""
NODES = ["truth_sim", "lidar", "navcam", "feature_camera", "centroid_camera", "dv_meter",
         "nav_filter", "guidance", "recorder", "bag_player"]
