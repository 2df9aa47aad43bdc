//! The README's configuration table matches the command line (`--help`):
//! every flag with its environment variable and default, and nothing else.

use clap::CommandFactory;
use headneck::config::Cli;

#[test]
fn readme_configuration_table_matches_the_flags() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = readme
        .split("## Configuration")
        .nth(1)
        .expect("README has a Configuration section");
    // Rows `| `--flag` | `ENV` | default | meaning |`.
    let rows: Vec<Vec<String>> = section
        .lines()
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("| `--"))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().trim_matches('`').to_string())
                .collect()
        })
        .collect();
    let cmd = Cli::command();
    let args: Vec<_> = cmd
        .get_arguments()
        .filter(|a| a.get_long().is_some_and(|l| l != "help" && l != "version"))
        .collect();
    for a in &args {
        let long = format!("--{}", a.get_long().unwrap());
        let row = rows
            .iter()
            .find(|r| r[0] == long)
            .unwrap_or_else(|| panic!("README configuration table lacks {long}"));
        let env = a.get_env().map(|e| e.to_string_lossy().into_owned());
        assert_eq!(Some(row[1].clone()), env, "{long}: environment variable");
        let default: Vec<String> = a
            .get_default_values()
            .iter()
            .map(|v| v.to_string_lossy().into_owned())
            .collect();
        let documented = &row[2];
        match default.as_slice() {
            [] => assert_eq!(documented, "none", "{long}: no default"),
            [d] if documented == "cores" => assert_eq!(
                d.parse::<usize>().unwrap(),
                std::thread::available_parallelism().map_or(2, |n| n.get()),
                "{long}"
            ),
            [d] => assert_eq!(documented, d, "{long}: default"),
            more => panic!("{long}: several defaults {more:?}"),
        }
    }
    for r in &rows {
        assert!(
            args.iter()
                .any(|a| format!("--{}", a.get_long().unwrap()) == r[0]),
            "README documents {} which is not a flag",
            r[0]
        );
    }
}
