//! The `mazeflow` binary: the demo window, and the headless runner, maze printer and sweep.

fn main() -> std::process::ExitCode {
    mazeflow::cli::main()
}
