"""Many runs: the paper's studies, sweeps and their aggregation, convergence, benchmarks, the
process pool, verification cases and the NumPy reference. Imports everything below it and render."""
