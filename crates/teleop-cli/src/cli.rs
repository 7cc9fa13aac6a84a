//! Command-line arguments (clap derive). The layout is the CLI contract (docs/README.md): other
//! tools script against it, so names and JSON shapes stay stable.

use clap::{Args, Parser, Subcommand, ValueEnum};

/// teleop: modelling and analysis of bilateral teleoperation systems.
#[derive(Debug, Parser)]
#[command(
    name = "teleop",
    version,
    about = "Modelling and analysis of bilateral teleoperation systems",
    long_about = "Modelling and analysis of bilateral teleoperation systems.\n\n\
        `teleop analyze` runs the main analysis of a teleoperation scenario (by default seed \
        000 Table I, PFPF at zero delay); \
        `teleop lti ...` are tools for single linear systems given as system files.\n\n\
        Exit codes: 0 success, 1 a computation failed, 2 bad input (malformed or inconsistent \
        file, bad option). Errors are one line on stderr naming the file or option.\n\n\
        Documentation: docs/README.md."
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Analyse a teleoperation scenario: hybrid matrix, transparency, passivity, stability, delay margin
    #[command(
        long_about = "Analyse a teleoperation scenario (docs/scenario.md): the two-port's hybrid \
        matrix H(jw) with exact delays and its deviation from the ideal [[0, 1], [-1, 0]], the \
        transmitted impedance and Z-width, the scattering norm (passivity) and Llewellyn's \
        absolute stability; the closed loop with its terminations: zero-delay poles with \
        neutral modes, the rightmost characteristic roots with delay (spectral collocation), \
        the delay margin and the delay-independent test; for sampled PEB the sampled loop's \
        stability, its largest stable gain and seed 002's condition (9).\n\n\
        Without SCENARIO: the built-in default, seed 000 Table I, PFPF at zero delay \
        (examples/human_pfpf.toml).\n\n\
        Exit codes: 0 analysed (also when the loop is unstable: that is a result), 1 a \
        computation failed, 2 bad scenario or option."
    )]
    Analyze(crate::commands::analyze::AnalyzeArgs),
    /// Linear time-invariant system tools: poles, zeros, freqresp, norm, c2d
    #[command(subcommand)]
    Lti(LtiCommand),
    /// Register two frames from paired poses (Kabsch-Umeyama), optionally robust to outliers
    #[command(
        long_about = "Least-squares rigid (or, with --scale, similarity) transform \
        `to = s R from + t` from paired poses (Kabsch-Umeyama; seed 000 §II-F: the headset \
        frame from the haptic device's). Orientations, when given as unit quaternions, enter \
        a joint cost with weight --orientation-weight. --robust rejects outliers (least \
        median of squares over random triples, then reweighted least squares).\n\n\
        JSON: {\"rotation\", \"quaternion\": [w, x, y, z], \"translation\", \"scale\", \
        \"homogeneous\", \"rms_position\", \"rms_angle\", \"residuals\": [{\"position\", \
        \"angle\", \"inlier\"}], ...}. Exit 2 for a malformed file or degenerate pairs \
        (fewer than 3, collinear without orientations, NaN)."
    )]
    Register(crate::commands::register::RegisterArgs),
    /// Size an analog PD controller on an FPAA under op-amp voltage limits (seed 002 §5)
    #[command(
        long_about = "Size an analog PD position controller on an FPAA (seed 002 §5): \
        the CAM gains G, G1, G2 of eq. (10) for the desired K_p, K_d and clock, the amplifier \
        ratio R5/R4, the saturation constraints (12)-(19) and the force capability (T_max, \
        F_max).\n\n\
        An infeasible design exits 1 with the violated constraint, both sides and the excess. \
        JSON: {\"g\", \"g1\", \"g2\", \"amplifier_ratio\", \"max_torque\", \"max_force\", \
        \"checks\": [{\"name\", \"value\", \"limit\", \"unit\", \"ok\"}], ...}."
    )]
    Fpaa(crate::commands::fpaa::FpaaArgs),
    /// Identification from logs: hybrid parameters by spectral analysis, grey-box model fits
    #[command(subcommand)]
    Identify(crate::commands::identify::IdentifyCommand),
    /// Structured singular value: upper and lower bounds of mu for a complex matrix
    #[command(
        long_about = "Bounds on the structured singular value mu of a complex matrix M \
        for a block structure (--blocks): rN a real scalar repeated N times, cN a complex \
        scalar repeated N times, cPxQ a full complex P x Q block.\n\n\
        The upper bound comes from D,G scalings optimised over the LMI of Fan, Tits & Doyle \
        (verified by an eigenvalue check of the returned scalings), the lower bound from power \
        iteration (Packard-Doyle, Young-Doyle for real blocks) with the destabilising Delta, \
        det(I - M Delta) = 0 checked. The gap between the bounds is always reported.\n\n\
        MATRIX is a JSON file {\"re\": [[..]], \"im\": [[..]]} (\"im\" may be omitted), \
        (sum of block columns) x (sum of block rows).\n\n\
        JSON: {\"upper\": x, \"lower\": y, \"gap\": .., \"relative_gap\": .., \"delta\": \
        {\"re\": .., \"im\": ..} or null, \"residual\": sigma_min(I - M Delta), \"osborne\": .., \
        \"lmi_max_eig\": .., \"blocks\": SPEC}."
    )]
    Mu(crate::commands::mu::MuArgs),
    /// Simulate a scenario's loop in time: tracking metrics, CSV time series, SVG plots
    #[command(
        long_about = "Simulate a teleoperation scenario (docs/scenario.md) in time: the same \
        closed loop that `teleop analyze` studies (operator model, novice and control law, or \
        master/slave robots with their terminations), discretised exactly (ZOH) at a fixed step \
        (default 1 ms; a sampled scenario at its period) with the network's delay as a whole \
        number of steps, driven by the [simulation.trajectory] (desired operator position for \
        the human kind, operator force for the robot kind).\n\n\
        Reports the RMS position and force tracking errors, steady-state errors over the dwells \
        of a step-like trajectory, the follower's lag by cross-correlation, an oscillation \
        index and the energy the channel absorbed. --csv writes the time series, --plots the \
        positions and forces.\n\n\
        Scenarios with human-loop options ([simulation] axes, environment, wall, rendering, \
        network, model, sensor, passivity) run the human-loop engine: contact, deadband, offset \
        limit, low-pass, packet loss and jitter, model-mediated estimation and passivity \
        control, with contact, passivity and estimate metrics and energy/estimate plots.\n\n\
        Exit codes: 0 simulated (also when the loop diverges: that is a result), 1 a \
        computation failed, 2 bad scenario or option."
    )]
    Simulate(crate::commands::simulate::SimulateArgs),
    /// Quantitative comparison of teleoperation systems (seed 003): feasibility and Q_beta over gear ratios
    #[command(
        long_about = "Quantitative comparison (QC) of bilateral teleoperation systems, seed 003: \
        for every sensory configuration (FSLAVE, FBOTH, FNONE, FMASTER) and gear-ratio pair of \
        the grid, the feasibility type of the task-dependent performance objective (Table II: \
        1 feasible, 2 feasible when relaxed, 3 not stabilisable with the required margins) and, \
        for type 1, the prioritised measures Q_beta (eqs. 16-23; force then position by \
        default) by bisection on beta with a controller synthesis inside, each closed loop \
        certified by mu analysis.\n\n\
        SCENARIO is a QC scenario file (docs/commands/qc.md, examples/qc_phantom.toml); \
        --case-study runs seed 003 section IV (Table III, the PHANTOM, gear ratios 0.1-10, \
        4 x 10 x 10 cells). --out DIR keeps one JSON file per cell and resumes from it; \
        `touch DIR/STOP`, Ctrl-C or SIGTERM stops after the running cells (a second signal \
        stops at once; the finished cells are kept). --plots DIR writes the heatmaps of Figs \
        6-9.\n\n\
        JSON: {\"best_force\": [{\"config\", \"q\", \"nm\", \"ns\"}], \"best_position\", \
        \"cells\": [{\"config\", \"nm\", \"ns\", \"type\", \"q_force\", \"q_position\", \
        \"q_force_normalised\", ...}], \"interrupted\", ...}. Exit codes: 0 done (also when \
        interrupted or when cells are infeasible), 1 a computation failed, 2 bad scenario or \
        option."
    )]
    Qc(crate::commands::qc::QcArgs),
    /// Run one of the papers' experiments and print its tables (see --list)
    #[command(
        long_about = "Run one of the papers' experimental protocols in simulation and print \
        its results laid out like the paper's tables, with the gains and parameters used \
        (docs/commands/experiment.md). `teleop experiment --list` names them: peb-sampling \
        (seed 002 §6) and the others registered.\n\n\
        --quick runs a short version of the protocol; --csv DIR writes each table as \
        DIR/NAME_TABLE.csv; --runs N and --seed set Monte Carlo experiments; --time-limit S \
        stops between runs after S seconds and reports the runs done, marked interrupted \
        (Ctrl-C or SIGTERM does the same; a second signal stops at once). A progress bar is \
        drawn on stderr when it is a terminal; --progress writes progress lines when it is not.\n\n\
        JSON: {\"name\", \"title\", \"engine\", \"parameters\": [{\"name\", \"description\", \
        \"values\": [{\"name\", \"value\", \"unit\"}]}, ..], \
        \"tables\": [{\"id\", \"title\", \"columns\", \"rows\"}], \"notes\", \
        \"interrupted\"}; cells are numbers in the unit of their column or texts such as \
        \"unstable\".\n\n\
        Exit codes: 0 ran (unstable runs are results), 1 a computation failed, 2 unknown \
        experiment or bad option."
    )]
    Experiment(crate::commands::experiment::ExperimentArgs),
    /// Robust stability margins of a scenario's uncertain parameters (mu, like robstab; seed 000 Table IV)
    #[command(
        long_about = "Robust stability margins for the uncertain parameters declared in the \
        scenario's [uncertainty] section (docs/scenario.md), in the manner of MATLAB's robstab: \
        bounds k_lower <= k <= k_upper on the factor k by which every declared range can grow \
        before the loop can lose stability, the critical frequency, and the destabilising \
        parameter values, verified by rebuilding the scenario with them and computing its \
        characteristic roots (delays exact: DDE spectrum). Without --group: the margin with \
        uncertainty on each group (operator, novice, environment; devices for robots), on \
        all, and on each parameter alone, printed like seed 000 Table IV (acceptable % \
        variation = 100 k x declared %).\n\n\
        The nominal loop must be stable (exit 1 otherwise). JSON: {\"margins\": [{\"uncertainty\", \
        \"k_lower\", \"k_upper\", \"critical_frequency\", \"values\", \"verification\", ...}], \
        \"single\": [...], \"average_all_percent\", ...}. Exit 2 for a bad scenario or option."
    )]
    Robust(crate::commands::robust::RobustArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell)
    #[command(
        long_about = "Print the completion script of teleop for SHELL on stdout, e.g. \
        `teleop completions bash > ~/.local/share/bash-completion/completions/teleop` or \
        `teleop completions zsh > ~/.zfunc/_teleop` (docs/README.md)."
    )]
    Completions(CompletionsArgs),
    /// Print the manual page (roff) of teleop or of one of its commands
    #[command(
        long_about = "Print the manual page of teleop in roff on stdout, e.g. \
        `teleop man > teleop.1 && man ./teleop.1`; `teleop man analyze` prints that of one \
        command (`teleop man lti norm` of a subcommand)."
    )]
    Man(ManArgs),
}

/// `teleop completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell to complete in
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `teleop man`.
#[derive(Debug, Args)]
pub struct ManArgs {
    /// The command whose page to print (e.g. `analyze`, `lti norm`); the whole program without
    #[arg(value_name = "COMMAND")]
    pub command: Vec<String>,
}

/// `teleop lti` subcommands.
#[derive(Debug, Subcommand)]
pub enum LtiCommand {
    /// Poles of a system: eigenvalues of A, or roots of den
    #[command(
        long_about = "Poles of a system: the eigenvalues of A, or the roots of den.\n\n\
        JSON: {\"poles\": [[re, im], ...]}, sorted by real then imaginary part. An input delay \
        adds no poles, so the poles of the delay-free part are exact; --pade N gives the poles \
        of the Padé approximation instead."
    )]
    Poles(SysArgs),
    /// Transmission zeros of a system
    #[command(
        long_about = "Transmission (invariant) zeros: the finite generalised eigenvalues \
        of the system pencil [A - sI, B; C, D], or the roots of num.\n\n\
        JSON: {\"zeros\": [[re, im], ...]}. An input delay adds no finite zeros; --pade N gives \
        the zeros of the Padé approximation instead."
    )]
    Zeros(SysArgs),
    /// Frequency response at given frequencies (rad/s)
    #[command(
        long_about = "Frequency response G(jw) (continuous) or G(e^{jwT}) (sampled) at \
        the frequencies of --w, in rad/s.\n\n\
        JSON: {\"w\": [...], \"response\": R} where R[k][i][j] is [re, im] of output i over \
        input j at w[k]. An input delay is applied exactly (e^{-jw tau})."
    )]
    Freqresp(FreqArgs),
    /// H-infinity and H2 norms
    #[command(
        long_about = "H-infinity norm (with the peak frequency, rad/s) and H2 norm.\n\n\
        --hinf --json: {\"hinf\": x, \"peak_frequency\": w, \"stable\": true}; a system that is \
        not asymptotically stable gives {\"hinf\": null, \"stable\": false} with exit code 0; \
        peak_frequency is null when the supremum is approached as w -> infinity.\n\
        --h2 --json: {\"h2\": x}; an infinite H2 norm (continuous D != 0, or unstable) is an \
        error (exit 1).\n\
        Neither flag: both, in one object; there an infinite H2 norm gives \"h2\": null and an \
        \"h2_note\" instead of an error. An input delay changes neither norm."
    )]
    Norm(NormArgs),
    /// Discretise a continuous-time system (ZOH, Tustin, backward difference)
    #[command(
        long_about = "Discretise a continuous-time system with sampling period --dt.\n\n\
        Methods: zoh (zero-order hold, exact for piecewise-constant inputs), tustin (bilinear \
        s = (2/T)(z-1)/(z+1), optionally prewarped to match at --prewarp rad/s), backward \
        (backward difference s = (z-1)/(Tz)).\n\n\
        JSON: a system file with \"dt\": T (state space for state-space input, num/den for a \
        transfer function). An input delay of a whole number of periods k = delay/dt becomes z^-k \
        (k extra states); any other delay needs --pade N."
    )]
    C2d(C2dArgs),
    /// H-infinity output-feedback synthesis for a generalised plant
    #[command(
        long_about = "H-infinity output-feedback synthesis: the smallest gamma (to --tol) for \
        which a controller u = K y stabilises the generalised plant PLANT and makes the \
        closed-loop H-infinity norm from w to z less than gamma, and the central controller \
        there (gamma-iteration on the two Riccati equations of Glover & Doyle 1988 / DGKF 1989, \
        with loop shifting and scaling for D11, D22 != 0 and non-normalised D12, D21).\n\n\
        PLANT is a state-space system file with inputs [w; u] and outputs [z; y]: the last \
        --ncon inputs are u, the last --nmeas outputs are y.\n\n\
        JSON: {\"gamma\": x, \"controller\": SYS, \"diagnostics\": {...}} with SYS a system \
        file (inputs named as y, outputs as u). A violated assumption (D12 or D21 rank, \
        stabilisability, an imaginary-axis zero with its frequency) or no solution up to \
        --gamma-max exits 1 naming it; an integrator that w does not drive can be treated with \
        --shift-axis-poles EPS."
    )]
    Hinfsyn(crate::commands::hinfsyn::HinfsynArgs),
    /// mu-synthesis by D-K iteration for a generalised plant with complex uncertainty blocks
    #[command(
        long_about = "mu-synthesis by D-K iteration (Doyle 1985; Balas et al., mu-Tools; \
        Skogestad & Postlethwaite, Multivariable Feedback Control, section 8.12): an H-infinity \
        controller (K step), the mu upper bound of the closed loop over frequency with its \
        D-scales, each D-scale fitted by a stable minimum-phase rational function (fixed or \
        automatic order, weighted towards the mu peak), the plant scaled by D and D^-1 and \
        re-synthesised; until mu stops decreasing by 0.5 % or --max-iter.\n\n\
        PLANT is a state-space system file with inputs [w_Delta; w_P; u] and outputs \
        [z_Delta; z_P; y]: the last --ncon inputs are u, the last --nmeas outputs y. --blocks \
        lists the uncertainty blocks (w_Delta = Delta z_Delta) and then the full performance \
        block, e.g. c1,c1,c2x2. The reported mu is the peak upper bound of the true closed \
        loop (teleop mu's analysis over frequency), not the synthesis's gamma; mu < 1 means \
        robust performance.\n\n\
        JSON: {\"mu\": x, \"mu_lower\": y, \"gamma\": g, \"hinf_mu\": h, \"iterations\": \
        [{\"iteration\", \"gamma\", \"mu_upper\", \"mu_lower\", \"peak_frequency\", \
        \"fit_orders\", \"controller_states\", \"accepted\"}, ...], \"controller\": SYS}."
    )]
    Musyn(crate::commands::musyn::MusynArgs),
}

/// The system-file argument and options shared by all `lti` subcommands.
#[derive(Debug, Args)]
pub struct SysArgs {
    /// System file: JSON or TOML (by extension, else by content); `-` reads stdin
    #[arg(value_name = "SYS")]
    pub sys: String,
    /// Print JSON instead of text
    #[arg(long)]
    pub json: bool,
    /// Replace an input delay by its Padé approximation of order N (1-20)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=20))]
    pub pade: Option<u8>,
}

/// Arguments of `teleop lti freqresp`.
#[derive(Debug, Args)]
pub struct FreqArgs {
    #[command(flatten)]
    /// System and shared options.
    pub common: SysArgs,
    /// Frequencies in rad/s: a list `0.1,1,10`, `logspace:A,B,N` (N points from 10^A to 10^B)
    /// or `linspace:A,B,N`
    #[arg(long, value_name = "GRID", required = true, allow_hyphen_values = true)]
    pub w: String,
}

/// Arguments of `teleop lti norm`.
#[derive(Debug, Args)]
pub struct NormArgs {
    #[command(flatten)]
    /// System and shared options.
    pub common: SysArgs,
    /// H-infinity norm and peak frequency
    #[arg(long)]
    pub hinf: bool,
    /// H2 norm
    #[arg(long)]
    pub h2: bool,
}

/// Discretisation methods of `teleop lti c2d`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Zero-order hold
    Zoh,
    /// Tustin (bilinear), optionally prewarped
    Tustin,
    /// Backward difference
    Backward,
}

impl Method {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Zoh => "zoh",
            Method::Tustin => "tustin",
            Method::Backward => "backward",
        }
    }
}

/// Arguments of `teleop lti c2d`.
#[derive(Debug, Args)]
pub struct C2dArgs {
    #[command(flatten)]
    /// System and shared options.
    pub common: SysArgs,
    /// Sampling period in seconds (> 0)
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub dt: f64,
    /// Discretisation method
    #[arg(long, value_enum, default_value_t = Method::Zoh)]
    pub method: Method,
    /// Tustin only: frequency (rad/s) at which the discrete response matches exactly
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    pub prewarp: Option<f64>,
}
