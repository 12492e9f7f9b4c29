use hitl_formation::sim::{DecentralizedScenario, LawKind, PaperScenario};
fn main() {
    for (law, fb) in [(LawKind::Gradient, false), (LawKind::Modified, false), (LawKind::Modified, true)] {
        let s = PaperScenario::<f64>::paper(law, fb);
        let mut h = 0u64;
        let sum = s.run(|x| { for v in x.followers.iter().chain([&x.force, &x.reference]) { for c in v.iter() { h = h.rotate_left(5) ^ c.to_bits(); } } }).unwrap();
        println!("{law:?} {fb} {h:x} {sum:?}");
        let s32 = PaperScenario::<f32>::paper(law, fb);
        let sum = s32.run(|_| {}).unwrap();
        println!("f32 {sum:?}");
    }
    for (delay, drop) in [(0, 0.0), (5, 0.1)] {
        let d = DecentralizedScenario { base: PaperScenario::<f64>::paper(LawKind::Modified, false), delay_ticks: delay, dropout: drop, max_age: 0.05 };
        println!("{:?}", d.run().unwrap());
    }
}
