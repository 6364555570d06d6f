fn main() {
    let mut plant = smfel::plant::MujocoPlant::from_xml("models/two_link.xml").unwrap();
    let r = smfel::check::cross_check(&mut plant, &Default::default()).unwrap();
    for row in &r.rows {
        println!("{:40} {:e} {}", row.quantity, row.worst, row.pass());
    }
    println!("{:?}", r.arm);
}
