"""PANTOMIME: predict, drive and check the motion of a muscle-driven mechanical human arm."""

__version__ = "0.1.0"
