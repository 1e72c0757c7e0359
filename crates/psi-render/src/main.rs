//! `psi-render`: see `psi-render --help` and docs/psi-render.md.

#![deny(clippy::unwrap_used, clippy::expect_used)]

use clap::Parser;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

static PANIC_MESSAGE: Mutex<Option<String>> = Mutex::new(None);

fn main() -> ExitCode {
    // Panics are caught and reported as one line (the reader catches those of
    // malformed files itself); keep the default hook from printing them.
    std::panic::set_hook(Box::new(|info| {
        if let Ok(mut m) = PANIC_MESSAGE.lock() {
            *m = Some(info.to_string().replace('\n', " "));
        }
    }));
    let cli = psi_render::cli::Cli::parse();
    // Ctrl-C (SIGINT) only sets a flag: the render polls it and
    // stops; the PNG is written atomically after the render, so an
    // interrupted run leaves nothing at the output path. Exit code 130.
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = Arc::clone(&cancel);
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::Relaxed));
    }
    match std::panic::catch_unwind(|| psi_render::cli::run_cancellable(cli, &cancel)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e @ psi_render::Error::Cancelled)) => {
            eprintln!("psi-render: {e}");
            ExitCode::from(130)
        }
        Ok(Err(e)) => {
            eprintln!("psi-render: error: {e}");
            ExitCode::FAILURE
        }
        Err(_) => {
            let msg = PANIC_MESSAGE
                .lock()
                .ok()
                .and_then(|m| m.clone())
                .unwrap_or_default();
            eprintln!("psi-render: error: internal error (please report): {msg}");
            ExitCode::from(2)
        }
    }
}
