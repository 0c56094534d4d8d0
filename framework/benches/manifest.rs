//! Manifest loading costs that grow with the manifest.
//!
//! `log_spec_keys`: the `[log]` check of up to 80 000 datastore keys (duplicates, column
//! names). It compared each key with every earlier one (80k keys: 43 s); a set makes it
//! linear.

use tact_framework::manifest::Manifest;

fn main() {
    divan::main();
}

/// A manifest whose `[log] datastore` lists `n` distinct keys.
fn manifest_with_log_keys(n: usize) -> Manifest {
    let keys: Vec<String> = (0..n).map(|i| format!("\"bench.key_{i}\"")).collect();
    let text = format!("[log]\ndatastore = [{}]\n", keys.join(", "));
    Manifest::parse("bench.toml", text).unwrap()
}

#[divan::bench(args = [1_000, 10_000, 80_000], sample_count = 5)]
fn log_spec_keys(bencher: divan::Bencher, n: usize) {
    let m = manifest_with_log_keys(n);
    bencher.bench_local(|| m.log_spec().unwrap());
}
