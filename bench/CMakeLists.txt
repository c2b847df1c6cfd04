# Benchmarks are added with the libraries they measure.
