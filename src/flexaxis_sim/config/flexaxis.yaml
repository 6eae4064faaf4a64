# flexaxis shared parameter file (filled in by the graph work)
