"""The hierarchical navigation stack: costmap, global planner, egocircle, gaps,
egoTEB-style local planner and the navigator gluing them (pure numpy/numba)."""
