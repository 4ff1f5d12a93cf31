//! The `reachgrasp` binary: the library's command line ([`reachgrasp::cli`]) with the
//! harness's own planners and study kinds.

fn main() {
    reachgrasp::cli::main()
}
