//! The `reachgrasp` binary: a thin shell over [`reachgrasp::cli`].

fn main() {
    std::process::exit(reachgrasp::cli::main_exit_code(std::env::args().collect()));
}
