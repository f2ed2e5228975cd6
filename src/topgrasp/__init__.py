"""topgrasp: physics-labelled grasp data and top-1 ranking (Kappler, Schaal, Bohg, ICRA 2016)."""

__version__ = "0.1.0"
