"""rosbag2 recording of the graph: MCAP (default) or sqlite3 bags written with rosbags.

``typestore`` (types from installed .msg files), ``writer`` (BagWriter with checkpoints),
``background`` (the writer thread), ``recover`` (repair after a crash) have no rclpy;
``node`` holds RecorderNode and the ``record`` program.
"""
