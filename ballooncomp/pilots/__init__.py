"""Pilots that are not learned: the planner (search with the world model) and scripted policies."""
