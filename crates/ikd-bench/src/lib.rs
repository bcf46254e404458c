//! Benchmark suite (placeholder).
