"""The policy benchmark: sensing policies (learned, RI-RRT*, heuristics) on paired seeds."""
