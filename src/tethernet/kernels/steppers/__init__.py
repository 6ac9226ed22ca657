"""The compiled steppers: common.py (what every stepper shares), dopri5.py, rkc.py (the
threads' damping sub-flow), verlet.py (semi-implicit) and drive.py (start / advance)."""
