//! Reading a kilobots run's `trajectory.csv` frame by frame.

use std::io::BufRead;

use thiserror::Error;

use crate::colour::Class;
use crate::render::Robot;

/// Why a trajectory could not be read.
#[derive(Debug, Error)]
pub enum TrajectoryError {
    #[error("{file}: {message}")]
    Format { file: String, message: String },
    #[error("{file}:{line}: {message}")]
    Row { file: String, line: usize, message: String },
    #[error("{file}: {source}")]
    Io { file: String, source: std::io::Error },
}

/// The robots of one recorded loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub replicate: u64,
    /// The loop (0-based).
    pub loop_index: u64,
    pub robots: Vec<Robot>,
}

/// The header kilobee writes.
pub const HEADER: &str = "replicate,loop,robot,x,y,heading,led";

/// The class of an LED as kilobee names it (`off` is `None`).
///
/// # Errors
///
/// A name other than off, red, green, blue, white.
pub fn led(name: &str) -> Result<Option<Class>, String> {
    match name {
        "off" => Ok(None),
        "red" => Ok(Some(Class::Red)),
        "green" => Ok(Some(Class::Green)),
        "blue" => Ok(Some(Class::Blue)),
        "white" => Ok(Some(Class::White)),
        _ => Err(format!("led `{name}`: allowed off, red, green, blue, white")),
    }
}

/// Calls `each` with every frame of `replicate` (of every replicate when
/// `None`) in file order (rows of one frame are consecutive, as kilobee writes
/// them), holding one frame at a time.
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
    let mut lines = reader.lines();
    let io = |source| TrajectoryError::Io { file: file.into(), source };
    let header = lines.next().transpose().map_err(io)?.unwrap_or_default();
    if header.trim() != HEADER {
        return Err(TrajectoryError::Format {
            file: file.into(),
            message: format!("header `{header}`: allowed {HEADER}"),
        }
        .into());
    }
    let mut current: Option<Frame> = None;
    for (i, line) in lines.enumerate() {
        let line = line.map_err(io)?;
        if line.trim().is_empty() {
            continue;
        }
        let row = |message: String| TrajectoryError::Row { file: file.into(), line: i + 2, message };
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 {
            return Err(row(format!("{} fields: allowed 7 as in the header", f.len())).into());
        }
        let int = |s: &str| s.trim().parse::<u64>().map_err(|_| row(format!("`{s}` is not a whole number")));
        let num = |s: &str| s.trim().parse::<f64>().map_err(|_| row(format!("`{s}` is not a number")));
        let rep = int(f[0])?;
        if replicate.is_some_and(|r| r != rep) {
            continue;
        }
        let loop_index = int(f[1])?;
        let robot = Robot {
            id: int(f[2])? as u32,
            x: num(f[3])?,
            y: num(f[4])?,
            heading: num(f[5])?,
            led: led(f[6].trim()).map_err(&row)?,
        };
        match current.as_mut() {
            Some(fr) if fr.loop_index == loop_index && fr.replicate == rep => fr.robots.push(robot),
            _ => {
                if let Some(done) = current.take() {
                    each(done)?;
                }
                current = Some(Frame { replicate: rep, loop_index, robots: vec![robot] });
            }
        }
    }
    if let Some(done) = current {
        each(done)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_of_one_replicate() {
        let text = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,red\n0,0,1,3.0,4.0,0.1,off\n1,0,0,9.0,9.0,0.0,blue\n0,800,0,1.5,2.5,0.6,green\n0,800,1,3.5,4.5,0.2,white\n";
        let mut frames = Vec::new();
        for_each_frame::<_, TrajectoryError>(text.as_bytes(), "t.csv", Some(0), |f| {
            frames.push(f);
            Ok(())
        })
        .unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[1].loop_index, 800);
        assert_eq!(frames[0].robots[1].led, None);
        let mut all = Vec::new();
        for_each_frame::<_, TrajectoryError>(text.as_bytes(), "t.csv", None, |f| {
            all.push((f.replicate, f.loop_index, f.robots.len()));
            Ok(())
        })
        .unwrap();
        assert_eq!(all, vec![(0, 0, 2), (1, 0, 1), (0, 800, 2)]);
        assert_eq!(frames[1].robots[1].led, Some(Class::White));
        let bad = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,purple\n";
        let e = for_each_frame::<_, TrajectoryError>(bad.as_bytes(), "t.csv", Some(0), |_| Ok(())).unwrap_err();
        assert_eq!(e.to_string(), "t.csv:2: led `purple`: allowed off, red, green, blue, white");
    }
}
