//! The columns of every CSV file kilobee writes and reads back, each header
//! spelled once.
//!
//! | file | header | written by |
//! |---|---|---|
//! | `timeseries.csv` | [`timeseries_header`]: `replicate,step,f_0..f_k`; without a model [`camera_timeseries_header`]: `replicate,window,off,red,..,cyan` (whole counts) | `kilobee run`, every level |
//! | `detections.csv` | [`detections_header`]: `replicate,window,robot,detected,site_1..site_k` | `kilobee run`, kilobots |
//! | `trajectory.csv` | [`TRAJECTORY_HEADER`] | `kilobee run`, kilobots and quenched ([`crate::trajectory`]) |
//! | `contacts.csv` | [`CONTACTS_HEADER`] | `kilobee run`, kilobots |
//! | `serial.csv` | [`SERIAL_HEADER`] | `kilobee run`, kilobots with a C program |
//! | `botinfo.csv` | [`BOTINFO_HEADER`] | `kilobee run`, kilobots with a C program and a trajectory |
//! | `counts.csv` | [`COUNTS_HEADER`] | `kilobee count`, read by `kilobee analyse` |
//! | `truth.csv` | [`TRUTH_HEADER`] | `kilobee render` |
//! | `percolation.csv` | [`PERCOLATION_HEADER`] | `kilobee percolation` |

/// A fixed header from one list of `$n` names: `$columns` the names (for
/// readers), `$header` the first line of the file (for writers).
macro_rules! fixed {
    ($(#[$doc:meta])* $columns:ident, $header:ident: $n:literal = [$first:literal $(, $name:literal)* $(,)?]) => {
        $(#[$doc])*
        pub const $columns: [&str; $n] = [$first $(, $name)*];
        #[doc = concat!("`", $first $(, ",", $name)*, "`: [`", stringify!($columns), "`] as the file's first line.")]
        pub const $header: &str = concat!($first $(, ",", $name)*);
    };
}

fixed! {
    /// `trajectory.csv`: one row per robot per recorded loop (quenched: the
    /// step, heading 0); `led` is a [`crate::Led`] name.
    TRAJECTORY_COLUMNS, TRAJECTORY_HEADER: 7 = ["replicate", "loop", "robot", "x", "y", "heading", "led"]
}

fixed! {
    /// `contacts.csv`: one row per link of each time-integrated network, the
    /// smallest distance reached in cm.
    CONTACTS_COLUMNS, CONTACTS_HEADER: 6 = ["replicate", "window", "delta_t", "i", "j", "distance"]
}

fixed! {
    /// `serial.csv`: one row per line a robot's program printed (kilolib's
    /// `debug.h`: what the serial cable shows), without its line break; `line`
    /// is CSV-quoted text.
    SERIAL_COLUMNS, SERIAL_HEADER: 4 = ["replicate", "loop", "robot", "line"]
}

fixed! {
    /// `botinfo.csv`: one row per robot per trajectory frame whose program has
    /// Kilombo's `botinfo` callback; `text` is CSV-quoted text.
    BOTINFO_COLUMNS, BOTINFO_HEADER: 4 = ["replicate", "loop", "robot", "text"]
}

fixed! {
    /// `counts.csv`: the LEDs counted in one frame per window, whether the
    /// frame's total was accepted and, when not, why (`too_few`, `too_many`,
    /// `blobs_too_large`, `unreadable: ...`; empty when accepted).
    COUNTS_COLUMNS, COUNTS_HEADER: 9 = ["window", "frame", "red", "green", "blue", "white", "total", "accepted", "reason"]
}

fixed! {
    /// `truth.csv`: the LEDs drawn in each rendered frame.
    TRUTH_COLUMNS, TRUTH_HEADER: 8 = ["window", "frame", "loop", "red", "green", "blue", "white", "total"]
}

fixed! {
    /// `percolation.csv`: cluster observables against `r_int`, each with its
    /// standard error.
    PERCOLATION_COLUMNS, PERCOLATION_HEADER: 8 = [
        "r_int",
        "eta",
        "mean_size",
        "mean_size_se",
        "largest_fraction",
        "largest_fraction_se",
        "mean_degree",
        "mean_degree_se",
    ]
}

/// Header of `timeseries.csv` for `k` sites: `replicate,step,f_0,..,f_k`.
pub fn timeseries_header(k: usize) -> String {
    let mut h = String::from("replicate,step");
    for s in 0..=k {
        h.push_str(&format!(",f_{s}"));
    }
    h
}

/// Header of `timeseries.csv` of a run without a model, whose rows hold
/// robots per camera colour: `replicate,window,<names>` (the colour names,
/// `off,red,green,blue,white,yellow,magenta,cyan`).
pub fn camera_timeseries_header<S: AsRef<str>>(names: &[S]) -> String {
    let mut h = String::from("replicate,window");
    for name in names {
        h.push(',');
        h.push_str(name.as_ref());
    }
    h
}

/// Header of `detections.csv` for `k` sites:
/// `replicate,window,robot,detected,site_1,..,site_k`.
pub fn detections_header(k: usize) -> String {
    let mut h = String::from("replicate,window,robot,detected");
    for j in 1..=k {
        h.push_str(&format!(",site_{j}"));
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_as_written() {
        // Pinned: scripts and notebooks read these files by column name.
        assert_eq!(timeseries_header(2), "replicate,step,f_0,f_1,f_2");
        let colours = ["off", "red", "green", "blue", "white", "yellow", "magenta", "cyan"];
        assert_eq!(camera_timeseries_header(&colours), "replicate,window,off,red,green,blue,white,yellow,magenta,cyan");
        assert_eq!(detections_header(2), "replicate,window,robot,detected,site_1,site_2");
        assert_eq!(detections_header(0), "replicate,window,robot,detected");
        assert_eq!(TRAJECTORY_HEADER, "replicate,loop,robot,x,y,heading,led");
        assert_eq!(CONTACTS_HEADER, "replicate,window,delta_t,i,j,distance");
        assert_eq!(SERIAL_HEADER, "replicate,loop,robot,line");
        assert_eq!(BOTINFO_HEADER, "replicate,loop,robot,text");
        assert_eq!(COUNTS_HEADER, "window,frame,red,green,blue,white,total,accepted,reason");
        assert_eq!(TRUTH_HEADER, "window,frame,loop,red,green,blue,white,total");
        assert_eq!(
            PERCOLATION_HEADER,
            "r_int,eta,mean_size,mean_size_se,largest_fraction,largest_fraction_se,mean_degree,mean_degree_se"
        );
    }

    #[test]
    fn columns_make_their_header() {
        for (columns, header) in [
            (&TRAJECTORY_COLUMNS[..], TRAJECTORY_HEADER),
            (&CONTACTS_COLUMNS, CONTACTS_HEADER),
            (&SERIAL_COLUMNS, SERIAL_HEADER),
            (&BOTINFO_COLUMNS, BOTINFO_HEADER),
            (&COUNTS_COLUMNS, COUNTS_HEADER),
            (&TRUTH_COLUMNS, TRUTH_HEADER),
            (&PERCOLATION_COLUMNS, PERCOLATION_HEADER),
        ] {
            assert_eq!(columns.join(","), header);
        }
    }
}
