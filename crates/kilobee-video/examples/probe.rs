use kilobee_video::count::{Config, Counter};
use kilobee_video::roi::Roi;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let img = kilobee_video::frames::read(std::path::Path::new(&a[1])).unwrap();
    let c = Counter::new(&Config::default()).count(&img, &Roi::Full);
    for l in &c.leds {
        let b = &l.blob;
        let px = img.get_pixel(b.x as u32, b.y as u32).0;
        println!(
            "{:7.1} {:7.1} area {:4} peak {:3} hue {:6.1} sat {:.2} centre {:?} {}",
            b.x,
            b.y,
            b.area,
            b.peak,
            b.colour.hue(),
            b.colour.saturation(),
            px,
            l.class.name()
        );
    }
}
