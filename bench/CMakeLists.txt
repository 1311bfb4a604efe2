# Benchmarks (throughput against naive references in the same process).
