//! Helpers shared by the CLI tests: scratch folders and small studies built from the embedded
//! default engine.

use std::path::PathBuf;
use std::process::Output;

/// An empty scratch folder `lubeopt-<prefix>-<name>-<pid>` in the system temp dir.
pub fn tmp(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lubeopt-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The default engine study renamed `name`, with only its `condition` (e.g. `"1400rpm"`), at a
/// time share of 100 %.
pub fn engine_one_condition(condition: &str, name: &str) -> String {
    let mut out = String::new();
    for (i, block) in lubeopt::study::DEFAULT_ENGINE_STUDY
        .split("[[condition]]")
        .enumerate()
    {
        if i == 0 {
            out.push_str(block);
        } else if block.contains(&format!("\"{condition}\"")) {
            out.push_str("[[condition]]");
            for line in block.split_inclusive('\n') {
                if line.starts_with("time_share_pct") {
                    out.push_str("time_share_pct = 100.0\n");
                } else {
                    out.push_str(line);
                }
            }
        }
    }
    out.replace("name = \"default-engine\"", &format!("name = \"{name}\""))
}

/// The stderr of a run that must have been refused as bad input: exit code 2, no panic.
pub fn refused(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}
