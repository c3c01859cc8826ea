//! `trajectory.csv`: every robot's position, heading and LED at each recorded
//! loop, written row by row and read back frame by frame.
//!
//! Rows are grouped by replicate, then loop, then robot id, as `kilobee run`
//! writes them; the columns are [`TRAJECTORY_HEADER`].

use std::io::BufRead;

use thiserror::Error;

use crate::columns::{TRAJECTORY_COLUMNS, TRAJECTORY_HEADER};
use crate::led::Led;
use crate::row::Row;

/// Why a trajectory could not be read.
#[derive(Debug, Error)]
pub enum TrajectoryError {
    /// The file as a whole is wrong: its header is not [`TRAJECTORY_HEADER`].
    #[error("{file}: {message}")]
    Format {
        /// The file, as named by the caller.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// One row is wrong: field count, a number, or an LED name.
    #[error("{file}:{line}: {message}")]
    Row {
        /// The file, as named by the caller.
        file: String,
        /// Line number in the file, 1-based (the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Reading the file failed.
    #[error("{file}: {source}")]
    Io {
        /// The file, as named by the caller.
        file: String,
        /// The read error.
        source: std::io::Error,
    },
}

/// One robot at one recorded loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Robot id, as in the `robot` column.
    pub id: u32,
    /// Centre's x, cm from the arena centre.
    pub x: f64,
    /// Centre's y, cm from the arena centre.
    pub y: f64,
    /// Heading, radians.
    pub heading: f64,
    /// The colour its LED shows at this loop.
    pub led: Led,
}

/// The robots of one recorded loop, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Replicate the frame belongs to (0-based).
    pub replicate: u64,
    /// The loop (0-based; quenched: the step).
    pub loop_index: u64,
    /// Every robot of the loop, in file order (by id as `kilobee run` writes).
    pub robots: Vec<Robot>,
    /// The line of the frame's first row, 1-based (for a caller's messages).
    pub line: usize,
}

/// Puts one row of `trajectory.csv` into `row`, for the caller to write.
pub fn push_row<'r>(row: &'r mut Row, replicate: u64, loop_index: u64, robot: &Robot) -> &'r mut Row {
    row.int(replicate).int(loop_index).int(robot.id).float(robot.x).float(robot.y).float(robot.heading);
    row.text(robot.led.name())
}

/// Calls `each` with every frame of `replicate` (of every replicate when
/// `None`) in file order, holding one frame at a time. `file` names the
/// source in errors.
///
/// # Errors
///
/// A wrong header or row, a read error, or what `each` returns.
///
/// # Complexity
///
/// One pass over the file; memory of one frame.
pub fn for_each_frame<R: BufRead, E: From<TrajectoryError>>(
    reader: R,
    file: &str,
    replicate: Option<u64>,
    mut each: impl FnMut(Frame) -> Result<(), E>,
) -> Result<(), E> {
    let mut lines = reader.lines();
    let io = |source| TrajectoryError::Io { file: file.into(), source };
    let header = lines.next().transpose().map_err(io)?.unwrap_or_default();
    if header.trim() != TRAJECTORY_HEADER {
        return Err(TrajectoryError::Format {
            file: file.into(),
            message: format!("header `{header}`: allowed {TRAJECTORY_HEADER}"),
        }
        .into());
    }
    let mut current: Option<Frame> = None;
    // Replicates finished, and the line each frame began on (for messages).
    let (mut done_reps, mut first_line) = (Vec::<u64>::new(), 0usize);
    let mut rows = 0usize;
    for (i, line) in lines.enumerate() {
        let line = line.map_err(io)?;
        if line.trim().is_empty() {
            continue;
        }
        let row = |message: String| TrajectoryError::Row { file: file.into(), line: i + 2, message };
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != TRAJECTORY_COLUMNS.len() {
            return Err(
                row(format!("{} fields: allowed {} as in the header", f.len(), TRAJECTORY_COLUMNS.len())).into()
            );
        }
        let int = |s: &str| s.trim().parse::<u64>().map_err(|_| row(format!("`{s}` is not a whole number")));
        let num = |s: &str, what: &str| match s.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(x) => Err(row(format!("{what} {x}: allowed a finite number"))),
            Err(_) => Err(row(format!("`{s}` is not a number"))),
        };
        let rep = int(f[0])?;
        if replicate.is_some_and(|r| r != rep) {
            continue;
        }
        rows += 1;
        let loop_index = int(f[1])?;
        let id = int(f[2])?;
        let robot = Robot {
            id: u32::try_from(id).map_err(|_| row(format!("robot {id}: allowed at most {}", u32::MAX)))?,
            x: num(f[3], "x")?,
            y: num(f[4], "y")?,
            heading: num(f[5], "heading")?,
            led: f[6].trim().parse::<Led>().map_err(|e| row(e.to_string()))?,
        };
        match current.as_mut() {
            Some(fr) if fr.loop_index == loop_index && fr.replicate == rep => fr.robots.push(robot),
            _ => {
                if let Some(done) = current.take() {
                    let (last_rep, last_loop) = (done.replicate, done.loop_index);
                    emit(done, file, first_line, &mut each)?;
                    if rep == last_rep && loop_index <= last_loop {
                        return Err(row(format!(
                            "loop {loop_index} after loop {last_loop} of replicate {rep}: rows go by replicate, then by loop, each frame once"
                        ))
                        .into());
                    }
                    // One replicate read from an interleaved file is fine; all of them go in order.
                    if rep != last_rep && replicate.is_none() {
                        done_reps.push(last_rep);
                        if done_reps.contains(&rep) {
                            return Err(row(format!(
                                "replicate {rep} again after replicate {last_rep}: rows go by replicate, then by loop"
                            ))
                            .into());
                        }
                    }
                }
                first_line = i + 2;
                current = Some(Frame { replicate: rep, loop_index, robots: vec![robot], line: i + 2 });
            }
        }
    }
    if let Some(done) = current {
        emit(done, file, first_line, &mut each)?;
    }
    // A replicate asked for and absent is the caller's to name (it knows why it asked).
    if rows == 0 && replicate.is_none() {
        return Err(TrajectoryError::Format { file: file.into(), message: "no rows after the header".into() }.into());
    }
    Ok(())
}

/// Hands on a finished frame, after checking that no robot is in it twice.
fn emit<E: From<TrajectoryError>>(
    frame: Frame,
    file: &str,
    line: usize,
    each: &mut impl FnMut(Frame) -> Result<(), E>,
) -> Result<(), E> {
    let mut ids: Vec<u32> = frame.robots.iter().map(|r| r.id).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(TrajectoryError::Row {
            file: file.into(),
            line,
            message: format!(
                "robot {} twice in loop {} of replicate {}: one row per robot and frame",
                w[0], frame.loop_index, frame.replicate
            ),
        }
        .into());
    }
    each(frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(text: &str, replicate: Option<u64>) -> Result<Vec<Frame>, TrajectoryError> {
        let mut out = Vec::new();
        for_each_frame::<_, TrajectoryError>(text.as_bytes(), "t.csv", replicate, |f| {
            out.push(f);
            Ok(())
        })?;
        Ok(out)
    }

    #[test]
    fn frames_of_one_replicate() {
        let text = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,red\n0,0,1,3.0,4.0,0.1,off\n1,0,0,9.0,9.0,0.0,blue\n0,800,0,1.5,2.5,0.6,green\n0,800,1,3.5,4.5,0.2,white\n";
        let one = frames(text, Some(0)).unwrap();
        assert_eq!(one.len(), 2);
        assert_eq!(one[1].loop_index, 800);
        assert_eq!(one[0].robots[1].led, Led::Off);
        assert_eq!(one[1].robots[1].led, Led::White);
        // Every replicate at once: the rows must go replicate by replicate.
        let e = frames(text, None).unwrap_err().to_string();
        assert_eq!(e, "t.csv:5: replicate 0 again after replicate 1: rows go by replicate, then by loop");
        let grouped = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,red\n0,800,0,1.5,2.5,0.6,green\n1,0,0,9.0,9.0,0.0,blue\n";
        let all: Vec<_> =
            frames(grouped, None).unwrap().iter().map(|f| (f.replicate, f.loop_index, f.robots.len())).collect();
        assert_eq!(all, vec![(0, 0, 1), (0, 800, 1), (1, 0, 1)]);
    }

    #[test]
    fn rows_that_cannot_be_a_trajectory_are_refused() {
        let head = "replicate,loop,robot,x,y,heading,led\n";
        let err = |rows: &str| frames(&format!("{head}{rows}"), None).unwrap_err().to_string();
        assert_eq!(err("0,0,0,NaN,2.0,0.5,red\n"), "t.csv:2: x NaN: allowed a finite number");
        assert_eq!(err("0,0,0,1e400,2.0,0.5,red\n"), "t.csv:2: x inf: allowed a finite number");
        assert_eq!(
            err("0,0,3,1,2,0,red\n0,0,3,1,2,0,red\n"),
            "t.csv:2: robot 3 twice in loop 0 of replicate 0: one row per robot and frame"
        );
        assert!(err("0,800,0,1,2,0,red\n0,400,0,1,2,0,red\n").starts_with("t.csv:3: loop 400 after loop 800"));
        assert!(err("0,0,99999999999,1,2,0,red\n").contains("robot 99999999999: allowed at most"));
        assert_eq!(frames(head, None).unwrap_err().to_string(), "t.csv: no rows after the header");
        assert!(frames(&format!("{head}0,0,0,1,2,0,red\n"), Some(1)).unwrap().is_empty());
    }

    #[test]
    fn written_rows_read_back() {
        let mut text = format!("{TRAJECTORY_HEADER}\n");
        let mut line = 2;
        let mut row = Row::new();
        let mut written = Vec::new();
        for (rep, l) in [(0u64, 0u64), (0, 400), (1, 0)] {
            let robots: Vec<Robot> = (0..3u32)
                .map(|id| Robot {
                    id,
                    x: 0.1 * id as f64 - 1.0 / 3.0,
                    y: -2.5e-7 * l as f64,
                    heading: std::f64::consts::TAU - 1e-12 * id as f64,
                    led: Led::ALL[(id as usize + l as usize) % 5],
                })
                .collect();
            for r in &robots {
                push_row(&mut row, rep, l, r).append_to(&mut text);
            }
            written.push(Frame { replicate: rep, loop_index: l, robots, line });
            line += 3;
        }
        assert_eq!(text.lines().nth(1), Some("0,0,0,-0.3333333333333333,-0.0,6.283185307179586,off"));
        // Floats come back bit for bit.
        assert_eq!(frames(&text, None).unwrap(), written);
    }

    #[test]
    fn wrong_files_are_errors_with_their_line() {
        let e = |text: &str| frames(text, Some(0)).unwrap_err().to_string();
        let head = "replicate,loop,robot,x,y,heading,led\n";
        assert_eq!(
            e(&format!("{head}0,0,0,1.0,2.0,0.5,purple\n")),
            "t.csv:2: led `purple`: allowed off, red, green, blue, white"
        );
        assert_eq!(e(&format!("{head}\n0,0,0,1.0,2.0\n")), "t.csv:3: 5 fields: allowed 7 as in the header");
        assert_eq!(e(&format!("{head}0,x,0,1.0,2.0,0.5,red\n")), "t.csv:2: `x` is not a whole number");
        assert_eq!(e(&format!("{head}0,0,0,1.0,y,0.5,red\n")), "t.csv:2: `y` is not a number");
        assert_eq!(
            e("replicate,step,f_0\n"),
            "t.csv: header `replicate,step,f_0`: allowed replicate,loop,robot,x,y,heading,led"
        );
        assert!(frames("", None).is_err());
    }
}
