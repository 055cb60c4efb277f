"""Dataset access through nuscenes-devkit: tables, radar pcds, CAN bus, one frozen record per keyframe."""
