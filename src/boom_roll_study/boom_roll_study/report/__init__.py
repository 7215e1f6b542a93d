"""The study's reports: metrics and plots from bags (`report`), the repeatable wing-raise test
(`stationary-test`), model validation against a field bag (`validate`) and the study's
simulation experiments (`experiment`). Pure modules (stats, events, tables) carry no ROS;
bags are read with rosbags, never rclpy."""
