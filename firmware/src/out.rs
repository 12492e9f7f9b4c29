//! `key=value` lines on the host's stdout through semihosting, without
//! `core::fmt` (see the crate docs).

use cortex_m_semihosting::hio;

fn write(bytes: &[u8]) {
    if let Ok(mut h) = hio::hstdout() {
        // A lost line is not worth failing over; the exit code still counts.
        let _ = h.write_all(bytes);
    }
}

/// Prints `key` then `value` then a newline.
pub fn line(key: &str, value: &str) {
    write(key.as_bytes());
    write(value.as_bytes());
    write(b"\n");
}

/// Prints `key` then `n` in decimal then a newline.
pub fn num(key: &str, mut n: u32) {
    let mut buf = [0u8; 11];
    let mut start = buf.len() - 1;
    buf[start] = b'\n';
    for slot in buf.iter_mut().rev().skip(1) {
        *slot = b'0' + (n % 10) as u8;
        n /= 10;
        start -= 1;
        if n == 0 {
            break;
        }
    }
    write(key.as_bytes());
    if let Some(digits) = buf.get(start..) {
        write(digits);
    }
}

/// Prints `name`, `key`, then `n` in decimal then a newline.
#[cfg_attr(feature = "f32-only", allow(dead_code))]
pub fn prefixed_num(name: &str, key: &str, n: u32) {
    write(name.as_bytes());
    num(key, n);
}
