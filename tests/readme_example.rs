//! The README's Rust example is `examples/standing_loop.rs` (which `cargo test` compiles), line for
//! line, so the front door shows code that builds.

mod common;

use common::repo_path;

fn rust_block(readme: &str) -> Option<String> {
    let section = readme.split("## Your own loop, in Rust").nth(1)?;
    let block = section.split("```rust\n").nth(1)?.split("\n```").next()?;
    Some(format!("{block}\n"))
}

#[test]
fn the_readme_rust_example_is_the_compiled_example() {
    let readme = std::fs::read_to_string(repo_path("README.md")).unwrap();
    let example = std::fs::read_to_string(repo_path("examples/standing_loop.rs")).unwrap();
    let block = rust_block(&readme).expect("the README has a Rust example under its heading");
    let code: String = example
        .lines()
        .skip_while(|l| l.starts_with("//!") || l.is_empty())
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(
        block, code,
        "README.md's Rust example and examples/standing_loop.rs differ"
    );
}
