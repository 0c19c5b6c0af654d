"""rplab: an interactive lab for the RP robot of Robotics 2, September 19, 2024."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
__version__ = "0.1.0"
