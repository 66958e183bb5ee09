"""Reports and figures: the paper's Table 1 and Figures 1–6, the claims, flights of agents."""
