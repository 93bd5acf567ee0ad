//! Prints what `gdamp info LOG [--json]` prints, without the CLI.
//!
//!     cargo run -p gdamp-record --example log_info -- LOG [--json]

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let Some(path) = args.iter().find(|a| *a != "--json") else {
        eprintln!("usage: log_info LOG [--json]");
        std::process::exit(2);
    };
    match gdamp_record::info(path) {
        Ok(info) if json => println!("{}", serde_json::to_string_pretty(&info).expect("json")),
        Ok(info) => print!("{}", gdamp_record::render_text(&info)),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
