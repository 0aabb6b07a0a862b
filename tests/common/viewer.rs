//! A Rerun "viewer" for the binary's tests of `--connect` (`cli.rs`, `recording.rs`).

/// The address of a "viewer" that takes every connection and holds it open, silent, until the
/// test ends.
pub fn silent_viewer() -> String {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("a free port");
    let port = listener.local_addr().expect("bound").port();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for s in listener.incoming() {
            held.push(s);
        }
    });
    format!("rerun+http://127.0.0.1:{port}/proxy")
}
