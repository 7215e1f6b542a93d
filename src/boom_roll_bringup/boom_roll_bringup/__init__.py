"""The compositions a user runs: vehicle (bridge + controller + recorder) and bench (simulator +
controller + recorder, optionally through CAN), on plain rclpy executors.
"""
