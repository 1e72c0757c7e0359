//! Print psi-lookup's reading of each table file as one JSON line, for the
//! differential check against OpenEXR (`fuzz/exr_differential.py`):
//! `{"path", "ok": true, "width", "height", "mappings": [back, front],
//! "tolerance", "max_error_estimate", "bits": [entry bits as u32,
//! row-major]}` or
//! `{"path", "ok": false, "error"}`.
//!
//! ```sh
//! cargo run --release -p psi-lookup --example table_json -- FILE...
//! ```

use psi_lookup::PsiTable;
use serde_json::json;

fn main() {
    for path in std::env::args().skip(1) {
        let line = match std::fs::read(&path)
            .map_err(|e| e.to_string())
            .and_then(|bytes| PsiTable::from_bytes(&bytes).map_err(|e| e.to_string()))
        {
            Ok(table) => {
                let meta = table.meta();
                json!({
                    "path": path,
                    "ok": true,
                    "width": meta.width,
                    "height": meta.height,
                    "mappings": [meta.mapping_back.to_string(), meta.mapping_front.to_string()],
                    "tolerance": meta.tolerance,
                    "max_error_estimate": meta.max_error_estimate,
                    "bits": table.values().iter().map(|v| v.to_bits()).collect::<Vec<u32>>(),
                })
            }
            Err(error) => json!({"path": path, "ok": false, "error": error}),
        };
        println!("{line}");
    }
}
