# planner parameters: see README
