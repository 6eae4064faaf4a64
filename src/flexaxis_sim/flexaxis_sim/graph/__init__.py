"""Running the graph: :mod:`.launcher` (planner, axis and monitor as processes with one
parameter file), :mod:`.client` (goals in, move reports out) and :mod:`.demo` (the paper's
experiment through the graph)."""
