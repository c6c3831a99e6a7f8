"""Servo driver: stream instruction sets to the arm's 12 servos over real protocols."""
