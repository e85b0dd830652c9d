//! `cargo run -p custom-backend`: the example's lifecycle, printed.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let r = custom_backend::run()?;
    println!("backend: {}", r.backend);
    println!(
        "cart after {} cycles: p = {:.4} m (target {}), v = {:.4} m/s; {} optimal cycles",
        custom_backend::CYCLES,
        r.final_state[0],
        custom_backend::TARGET,
        r.final_state[1],
        r.optimal_cycles
    );
    println!(
        "backend calls: {} setups, {} solves, {} warm starts, {} iterations",
        r.setups, r.solves, r.warm_starts, r.iterations
    );
    Ok(())
}
