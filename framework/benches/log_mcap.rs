//! What a step of `tact run --log` costs the control loop for `log.mcap`: one
//! [`McapLogger::record`] of a phri_init-sized row (349 columns, two string columns, 60
//! link poses), the copy into a pooled buffer and the send to the writer thread (which
//! formats and compresses on its own core).

use tact_framework::log::{ColumnInfo, ColumnKind, FrameTree, McapLogger};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 2000)]
fn record_phri_init_row(bencher: divan::Bencher) {
    let dir = tempfile::tempdir().unwrap();
    let mut columns: Vec<ColumnInfo> = (0..347)
        .map(|i| ColumnInfo {
            name: format!("robot{}.q.j{i}", i / 60),
            unit: "rad".into(),
            kind: ColumnKind::Number,
        })
        .collect();
    for (name, kind) in [
        ("fsm.state", ColumnKind::State),
        ("event.devices", ColumnKind::Event),
    ] {
        columns.push(ColumnInfo {
            name: name.into(),
            unit: String::new(),
            kind,
        });
    }
    let mut header_columns = vec![serde_json::json!({"name": "t", "unit": "s", "kind": "number"})];
    header_columns.extend(
        columns
            .iter()
            .map(|c| serde_json::json!({"name": c.name, "unit": c.unit, "kind": c.kind.as_str()})),
    );
    let header = serde_json::json!({ "columns": header_columns });
    // Two robots of 30 bodies each (Pepper and the human model have about that many).
    let trees = (0..2)
        .map(|r| FrameTree {
            robot: format!("robot{r}"),
            bodies: (0..30).map(|b| format!("link{b}")).collect(),
            parents: (0..30).map(|b: usize| b.saturating_sub(1)).collect(),
            frames: Vec::new(),
        })
        .collect();
    let mut log = McapLogger::create(dir.path(), &columns, &header, &[], trees).unwrap();
    let numbers: Vec<f64> = (0..347).map(|i| i as f64 * 1e-3).collect();
    let texts = vec!["NavigateToHuman".to_string(), String::new()];
    let mut t = 0.0;
    let mut k = 0u64;
    bencher.bench_local(|| {
        t += 0.012;
        k += 1;
        log.record(
            t,
            &numbers,
            &texts,
            |poses| {
                for (i, p) in poses.iter_mut().enumerate() {
                    *p = [
                        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, i as f64, t, 0.0,
                    ];
                }
            },
            k % 41 == 0,
        )
        .unwrap();
    });
    log.finish(header).unwrap();
}
