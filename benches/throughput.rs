//! `cargo bench`: the throughput tables of `examples/bench.rs` (all scenes,
//! the 1M-particle box included), printed as markdown.

#[path = "../examples/bench.rs"]
mod bench;

fn main() {
    bench::table(false, &[]);
}
