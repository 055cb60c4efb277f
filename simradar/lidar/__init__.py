"""A spinning lidar (nuScenes LIDAR_TOP, Velodyne HDL-32E): beams, ray casting, returns, one sweep per call."""
