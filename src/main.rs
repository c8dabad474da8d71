//! The `bendprop` command line (in progress).

fn main() {
    println!("bendprop: command line in progress");
}
