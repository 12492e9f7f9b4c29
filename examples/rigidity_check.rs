//! Reports whether a formation is rigid, how far from flexible it is, and the
//! largest stable gain for a loop rate.
//!
//! ```text
//! cargo run --example rigidity_check -- FILE [--period SECONDS]
//! cargo run --example rigidity_check -- --pos "0,0 1,0 1,1 0,1" --edges "0-1 1-2 2-3 3-0 0-2"
//! ```
//!
//! A formation file has one item per line (`#` starts a comment):
//!
//! ```text
//! p 0.0 0.0 0.0      # position of the next agent (2 or 3 coordinates, m)
//! e 0 1              # edge between agents 0 and 1
//! ```
//!
//! Agents are numbered in the order of their `p` lines. Every position must
//! have the same number of coordinates.

use std::process::ExitCode;

use hitl_formation::framework::{full_rank, generic_rigidity_report};
use hitl_formation::{
    formation::Formation, framework::Framework, framework::pebble_game_2d, graph::Graph,
};
use nalgebra::SVector;

const MAX_AGENTS: usize = 256;
const MAX_EDGES: usize = 1024;
type G = Graph<MAX_AGENTS, MAX_EDGES>;

/// A parsed formation: positions (row per agent) and edges.
struct Input {
    positions: Vec<Vec<f64>>,
    edges: Vec<(usize, usize)>,
}

fn parse_number(s: &str, what: &str, line: usize) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("line {line}: {what} `{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("line {line}: {what} `{s}` is not finite"))
    }
}

fn parse_index(s: &str, line: usize) -> Result<usize, String> {
    s.parse()
        .map_err(|_| format!("line {line}: agent index `{s}` is not a non-negative integer"))
}

fn parse_file(text: &str) -> Result<Input, String> {
    let mut input = Input {
        positions: Vec::new(),
        edges: Vec::new(),
    };
    for (no, raw) in text.lines().enumerate() {
        let line = no + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let mut words = body.split_whitespace();
        match words.next() {
            Some("p") => {
                let coords = words
                    .map(|w| parse_number(w, "coordinate", line))
                    .collect::<Result<Vec<_>, _>>()?;
                input.positions.push(coords);
            }
            Some("e") => {
                let ends: Vec<&str> = words.collect();
                if ends.len() != 2 {
                    return Err(format!("line {line}: an edge needs two agent indices"));
                }
                input
                    .edges
                    .push((parse_index(ends[0], line)?, parse_index(ends[1], line)?));
            }
            Some(other) => {
                return Err(format!(
                    "line {line}: unknown item `{other}` (expected `p` or `e`)"
                ));
            }
            None => {}
        }
    }
    Ok(input)
}

fn parse_inline(pos: &str, edges: &str) -> Result<Input, String> {
    let positions = pos
        .split_whitespace()
        .map(|p| {
            p.split(',')
                .map(|c| parse_number(c, "coordinate", 1))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<Vec<_>, _>>()?;
    let edges = edges
        .split_whitespace()
        .map(|e| {
            let (a, b) = e
                .split_once('-')
                .ok_or_else(|| format!("edge `{e}` is not of the form i-j"))?;
            Ok((parse_index(a, 1)?, parse_index(b, 1)?))
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(Input { positions, edges })
}

fn analyse<const D: usize>(input: &Input, period: Option<f64>) -> Result<(), String> {
    let n = input.positions.len();
    let graph = G::from_edges(n, &input.edges).map_err(|e| format!("bad graph: {e}"))?;
    let x: Vec<SVector<f64, D>> = input
        .positions
        .iter()
        .map(|p| SVector::<f64, D>::from_iterator(p.iter().copied()))
        .collect();
    let fw = Framework::try_new(&graph, &x).map_err(|e| format!("bad positions: {e}"))?;
    let report = fw.rigidity_report(1e-9);
    let generic = generic_rigidity_report::<D, MAX_AGENTS, MAX_EDGES>(&graph);

    println!(
        "formation: {n} agents, {} edges, in R^{D}",
        graph.edge_count()
    );
    println!(
        "  edges needed for rigidity: {} (has {})",
        full_rank(n, D),
        graph.edge_count()
    );
    println!("  connected: {}", yes(graph.is_connected()));
    if D == 2 {
        let p = pebble_game_2d(&graph);
        println!(
            "  generically rigid (pebble game): {}  ({} independent, {} redundant edges)",
            yes(p.rigid),
            p.independent,
            p.redundant
        );
    }
    println!(
        "  generically rigid (rank at random positions): {}  (rank {} of {})",
        yes(generic.infinitesimally_rigid),
        generic.rank,
        generic.full_rank
    );
    println!(
        "  infinitesimally rigid at these positions: {}  (rank {} of {})",
        yes(report.infinitesimally_rigid),
        report.rank,
        report.full_rank
    );
    println!("  minimally rigid: {}", yes(report.minimally_rigid));
    println!(
        "  rigidity margin (eigenvalue {} of RᵀR): {:.6e} m²",
        D * n - report.full_rank + 1,
        report.margin
    );
    if generic.infinitesimally_rigid && !report.infinitesimally_rigid {
        println!("  note: the graph is rigid but these positions are degenerate (e.g. collinear)");
    }

    // The Euler-discretised gradient law is stable at the shape iff
    // T·δ·λ_max(2 RᵀR) < 2, i.e. δ·T < 1 / λ_max(RᵀR).
    match Formation::<f64, MAX_AGENTS, MAX_EDGES>::from_reference(graph.clone(), &x) {
        Err(e) => println!("  stable gain bound: none ({e})"),
        Ok(_) if report.lambda_max > 0.0 => {
            let bound = 1.0 / report.lambda_max;
            println!("  stable gain bound: δ·T < {bound:.6e} m⁻² (Euler step of law (6))");
            if let Some(t) = period {
                println!("  at T = {t} s: δ < {:.6e} 1/(m²·s)", bound / t);
            }
        }
        Ok(_) => println!("  stable gain bound: none (no edges)"),
    }
    Ok(())
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn run(args: &[String]) -> Result<(), String> {
    let mut file = None;
    let mut pos = None;
    let mut edges = None;
    let mut period = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--pos" => pos = Some(value("--pos")?),
            "--edges" => edges = Some(value("--edges")?),
            "--period" => {
                let t = parse_number(&value("--period")?, "period", 0)?;
                if t <= 0.0 {
                    return Err("--period must be positive".into());
                }
                period = Some(t);
            }
            "-h" | "--help" => {
                println!(
                    "usage: rigidity_check FILE [--period T] | --pos \"x,y x,y ...\" --edges \"i-j ...\" [--period T]"
                );
                return Ok(());
            }
            f if !f.starts_with('-') && file.is_none() => file = Some(f.to_string()),
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    let input = match (file, pos, edges) {
        (Some(f), None, None) => {
            let text =
                std::fs::read_to_string(&f).map_err(|e| format!("cannot read `{f}`: {e}"))?;
            parse_file(&text)?
        }
        (None, Some(p), Some(e)) => parse_inline(&p, &e)?,
        (None, Some(_), None) | (None, None, Some(_)) => {
            return Err("--pos and --edges go together".into());
        }
        (None, None, None) => return Err("no formation given (try --help)".into()),
        _ => return Err("give either a file or --pos/--edges, not both".into()),
    };
    if input.positions.is_empty() {
        return Err("the formation has no agents".into());
    }
    if input.positions.len() > MAX_AGENTS {
        return Err(format!("at most {MAX_AGENTS} agents are supported"));
    }
    let dim = input.positions[0].len();
    if let Some((i, p)) = input
        .positions
        .iter()
        .enumerate()
        .find(|(_, p)| p.len() != dim)
    {
        return Err(format!(
            "agent {i} has {} coordinates, agent 0 has {dim}",
            p.len()
        ));
    }
    match dim {
        2 => analyse::<2>(&input, period),
        3 => analyse::<3>(&input, period),
        d => Err(format!("positions have {d} coordinates; 2 or 3 expected")),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rigidity_check: {e}");
            ExitCode::FAILURE
        }
    }
}
