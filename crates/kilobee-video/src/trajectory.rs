//! A recorded run's `trajectory.csv` read frame by frame as robots to draw
//! (the file and its reader: [`kilobee_format::trajectory`]).

use std::io::BufRead;

pub use kilobee_format::trajectory::TrajectoryError;

use crate::colour::Class;
use crate::render::Robot;

/// The robots of one recorded loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Replicate the frame belongs to (0-based).
    pub replicate: u64,
    /// The loop (0-based).
    pub loop_index: u64,
    /// Every robot of the loop, in file order.
    pub robots: Vec<Robot>,
}

/// Calls `each` with every frame of `replicate` (of every replicate when
/// `None`) in file order, holding one frame at a time, as
/// [`kilobee_format::trajectory::for_each_frame`] reads it; a robot whose LED
/// is off has no class.
///
/// # Errors
///
/// A wrong header or row, a read error, or what `each` returns.
pub fn for_each_frame<R: BufRead, E: From<TrajectoryError>>(
    reader: R,
    file: &str,
    replicate: Option<u64>,
    mut each: impl FnMut(Frame) -> Result<(), E>,
) -> Result<(), E> {
    kilobee_format::trajectory::for_each_frame(reader, file, replicate, |f| {
        let robots = f
            .robots
            .iter()
            .map(|r| Robot { id: r.id, x: r.x, y: r.y, heading: r.heading, led: Class::of_led(r.led) })
            .collect();
        each(Frame { replicate: f.replicate, loop_index: f.loop_index, robots })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_take_the_class_of_their_led() {
        let text = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,red\n0,0,1,3.0,4.0,0.1,off\n1,0,0,9.0,9.0,0.0,blue\n0,800,0,1.5,2.5,0.6,green\n0,800,1,3.5,4.5,0.2,white\n";
        let mut frames = Vec::new();
        for_each_frame::<_, TrajectoryError>(text.as_bytes(), "t.csv", Some(0), |f| {
            frames.push(f);
            Ok(())
        })
        .unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[1].loop_index, 800);
        let leds: Vec<Vec<Option<Class>>> = frames.iter().map(|f| f.robots.iter().map(|r| r.led).collect()).collect();
        assert_eq!(leds, [[Some(Class::Red), None], [Some(Class::Green), Some(Class::White)]]);
        assert_eq!(frames[1].robots[1], Robot { id: 1, x: 3.5, y: 4.5, heading: 0.2, led: Some(Class::White) });
        let bad = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,purple\n";
        let e = for_each_frame::<_, TrajectoryError>(bad.as_bytes(), "t.csv", Some(0), |_| Ok(())).unwrap_err();
        assert_eq!(e.to_string(), "t.csv:2: led `purple`: allowed off, red, green, blue, white");
    }
}
