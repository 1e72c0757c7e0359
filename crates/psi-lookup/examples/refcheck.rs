fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let mut worst = (0.0f64, 0.0, 0.0);
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let got = psi_lookup::exact::psi(v[0], v[1]);
        let rel = ((got - v[2]) / v[2]).abs();
        if rel > worst.0 {
            worst = (rel, v[0], v[1]);
        }
    }
    println!("worst rel {:e} at {} {}", worst.0, worst.1, worst.2);
}
