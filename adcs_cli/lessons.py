"""Teaching text that more than one place shows, written once as plain data.

The viewer's guided tour (``adcs_viz.tour``) renders :data:`TOUR` as markdown in its panel; the
CLI prints the lessons it shares with the tour: :data:`WHY_NOON` (``adcs julian``),
:data:`TLE_IS_A_FIT` (``adcs tle parse``) and :data:`NO_SUN_IN_ECLIPSE` (``adcs sunsensor``).
A chapter that quotes one of these sentences must quote it as written here
(``tests/test_viz_lessons.py`` checks every chapter).

Plain data: no rich, typer or viser, so any renderer can import it cheaply. The shared lessons
are plain sentences (no markup: rich and markdown read brackets and stars differently). The CLI
shows them as paragraphs of :mod:`adcs_cli.cli.teaching`, wrapped at the terminal's width
without breaking a number from its unit: write numbers with their units ("1-3 km per day"),
and no marking is needed. The
tour's texts may use ``**bold**`` and hold ``{placeholders}``, filled by the viewer from the
scene's current state; each names the thesis equations it explains.
"""

from dataclasses import dataclass

# --- lessons the CLI prints too ---------------------------------------------------------------

WHY_NOON = (
    "Why the Julian day starts at noon: Joseph Scaliger (1583) counted days from 1 January "
    "4713 BC; John Herschel (1849) proposed using the count for astronomy, and astronomers "
    "began each day at noon so that one night of observations carries one date (a European "
    "night never crosses noon). So JD 2451545.0 is 2000-01-01 at 12:00, and midnight is .5."
)

TLE_IS_A_FIT = (
    "A TLE is a fit of mean elements for SGP4, not an exact state: its error grows by about "
    "1-3 km per day from the epoch (thesis 3.2.2), so use a TLE close to the time you need."
)

NO_SUN_IN_ECLIPSE = "In eclipse the six faces read only their dark noise: there is no Sun vector."


ONE_VECTOR_IS_NOT_ENOUGH = (
    "One vector is not enough: the field alone leaves the rotation about it free, since any "
    "turn about B fits the measurement equally well. A gyro carries the attitude from the last "
    "sunlit estimate through the eclipse, and the error about B grows while it does."
)


# --- the filter's steps (adcs filter, the viewer's filter layer, chapter 12) -------------------


@dataclass(frozen=True)
class FilterStep:
    """One step of the MEKF: what it does in plain words, then its formulas, one per line.

    ``formulas`` may hold ``{placeholders}`` for the run's settings (``{gate}``, ``{bound}``,
    ``{patience}``, ``{rejections}``, ``{bias_sigma}``); each line is at most 72 characters,
    so it fits an 80-column terminal with its indent and is never wrapped.
    """

    name: str
    source: str
    words: str
    formulas: tuple


FILTER_STEPS = (
    FilterStep(
        name="start",
        source="thesis eqs. (22)-(23)",
        words=(
            "The filter waits for the first trusted SVD solution and starts from it: its "
            "quaternion, its covariance P for the attitude, and the gyro's turn-on bias sigma "
            "for the bias (no correlation)."
        ),
        formulas=("q = q_SVD,  beta = 0,  P = [[P_SVD, 0], [0, ({bias_sigma})^2 I]]",),
    ),
    FilterStep(
        name="propagate",
        source="Markley & Crassidis 2014, sec. 6.2, propagation",
        words=(
            "Between vector epochs the gyro's rate, less the estimated bias, turns the "
            "attitude; the uncertainty grows by the gyro's two noises, the angle random walk "
            "sigma_v and the bias's random walk sigma_u."
        ),
        formulas=(
            "w = omega_meas - beta,   q <- dq(w dt) (x) q    (exact for a constant w)",
            "P <- Phi P Phi^T + Q,    Phi = exp of the error dynamics over dt",
            "Q_att = (sigma_v^2 dt + sigma_u^2 dt^3 / 3) I,  Q_bias = sigma_u^2 dt I",
        ),
    ),
    FilterStep(
        name="update",
        source="Markley & Crassidis 2014, sec. 6.2, update; the model of eq. (23)",
        words=(
            "Each measured unit vector b (the Sun when the satellite decides it is lit, the "
            "field always) is compared with the one the estimate predicts, b_hat = A(q) r; "
            "the gain K weighs the difference by the two uncertainties."
        ),
        formulas=(
            "y = (e2 . b, -e1 . b)    (e1, e2: a pair perpendicular to b_hat)",
            "S = H P H^T + sigma^2 I_2,   K = P H^T S^-1,   x = K y",
            "P <- (I - K H) P (I - K H)^T + K R K^T      (Joseph's form)",
            "NIS = y^T S^-1 y         (chi-square with 2 degrees of freedom)",
        ),
    ),
    FilterStep(
        name="reset",
        source="Markley & Crassidis 2014, sec. 6.2, reset",
        words=(
            "The small rotation the update estimated is folded into the quaternion and the "
            "bias correction into the bias; the error state is zero again, so the quaternion "
            "is never added to, only multiplied."
        ),
        formulas=("q <- normalise(dq(dtheta) (x) q),  beta <- beta + dbeta,  x <- 0",),
    ),
    FilterStep(
        name="health",
        source="the NIS test (chi-square gates): Bar-Shalom, Li & Kirubarajan 2001, ch. 5",
        words=(
            "An update whose NIS is beyond the gate is an outlier: rejected and counted. When "
            "the recent NIS stays too high, the filter is overconfident: it is declared "
            "diverged and restarts from the next trusted SVD solution."
        ),
        formulas=(
            "NIS > {gate}: rejected (a good vector is, once in 100,000)",
            "recent mean NIS > {bound} for {patience} updates in a row,",
            "or {rejections} rejections in a row: diverged, restart from the SVD",
        ),
    ),
)


# --- the guided tour ----------------------------------------------------------------------------


@dataclass(frozen=True)
class TourText:
    """What one tour step says: its title, the thesis equations, the text and the command.

    ``command`` is the ``adcs`` command line that prints the same numbers, with placeholders
    for the current values; ``no_command`` is shown instead when the moment has no such numbers
    (the SVD in eclipse).
    """

    title: str
    equations: str
    text: str
    command: str
    no_command: str = ""


TOUR = (
    TourText(
        title="Time and the inertial axes",
        equations="thesis eqs. 3-7",
        text=(
            "Everything starts from the time as a **Julian date**: now JD {jd}. The red, green "
            "and blue axes are **J2000**, the thesis' inertial frame (ECI): X points to the "
            "vernal equinox, Z to the mean pole of J2000.0. The Earth turns under them by the "
            "sidereal time; the grey **ECEF** axes turn with it (X through Greenwich).\n\n"
            + WHY_NOON
        ),
        command="adcs julian {time}",
    ),
    TourText(
        title="The Sun vector",
        equations="thesis eqs. 8-12",
        text=(
            "The almanac formula (eqs. 8-11) gives the **Sun's direction** from the date alone, "
            "good to about 0.01°. The yellow line is that direction seen from the satellite "
            "(eq. 12: the parallax is below 0.003° at LEO). The light comes from the same "
            "vector, so the day/night **terminator** is where the Sun is on the horizon."
        ),
        command="adcs sun {time} --r-sat-km {r_km}",
    ),
    TourText(
        title="The sun sensors",
        equations="thesis eqs. 13-17",
        text=(
            "Six photodiodes, one per face, read I = I_max cos(angle) when lit. "
            "The **lit faces** glow, brighter for a larger reading, and show their value. "
            "The difference of each opposite pair is one component of the Sun vector in the "
            "**body frame**. " + NO_SUN_IN_ECLIPSE + "{albedo_note}"
        ),
        command="adcs sunsensor --readings {readings}",
    ),
    TourText(
        title="The TLE and the orbit",
        equations="thesis tables 1-2",
        text=(
            "The two-line element set holds mean orbital elements. SGP4 turns them into a "
            "position at any time; the track is **one orbital period** ({period_min} min), "
            "white in sunlight and blue where the satellite is in the Earth's shadow. "
            + TLE_IS_A_FIT
        ),
        command="adcs tle propagate{tle_opt} --time {time}{sat_opt}",
    ),
    TourText(
        title="The eclipse",
        equations="thesis eqs. 18-20",
        text=(
            "Behind the Earth the satellite is in **eclipse**: the thesis' model is a cylinder "
            "of one Earth radius along the anti-Sun direction. The box turns dark blue. "
            "The conical model (chosen here) adds the **penumbra** (orange box), where part of "
            "the Sun's disc is hidden. No Sun vector in eclipse means no SVD estimate."
            "{eclipse_note}"
        ),
        command="adcs eclipse --r-eci-km {r_km} --sun-eci-km {sun_km} --model conical",
    ),
    TourText(
        title="ECEF and the IGRF field",
        equations="IGRF-14, Alken et al. 2021; frames: thesis sec. 3.2",
        text=(
            "The view is now **Earth-fixed**: the globe stands still and the orbit turns. "
            "The field model IGRF-14 is written in Earth-fixed coordinates, so the satellite's "
            "position goes J2000 -> ECEF, the field is evaluated there (magenta arrow, "
            "{b_nT} nT) and rotated back to J2000. Pink lines: the dipole part of the field."
        ),
        command="adcs igrf --time {time} --r-ecef-km {r_ecef_km}",
    ),
    TourText(
        title="The SVD estimate",
        equations="thesis eqs. 21-23",
        text=(
            "Two directions known in both frames (the Sun and B) fix the attitude: the SVD of "
            "B = sum a_i b_i r_i^T solves Wahba's problem. Thick solid axes: the truth; thin "
            "**dashed** pale axes x̂ ŷ ẑ, longer: the **estimate**, {error}. The cones are the "
            "1-σ pointing uncertainty of each axis from the covariance P, **drawn 3× wider**."
        ),
        command=(
            "adcs svd --sun-body {sun_body} --sun-eci {sun_eci} --mag-body {mag_body} "
            "--mag-eci {mag_eci} --sigma-sun-deg {sigma_sun_deg} --sigma-mag-deg {sigma_mag_deg}"
        ),
        no_command="(none at this moment: no Sun vector in eclipse, so no SVD; move the time)",
    ),
)

# Step 3's words on Earth albedo (the viewer's "Earth albedo" folder and layer).
ALBEDO_OFF_NOTE = (
    "\n\nThe sunlit Earth below lights the faces too (**Earth albedo**, which the thesis leaves "
    "out): switch it on in the Earth albedo folder, and show the Earth albedo layer to see the "
    "ground the satellite sees and the vector its light adds."
)
ALBEDO_ON_NOTE = (
    "\n\n**Earth albedo** is on ({albedo}): the sunlit ground adds {reading} I_max to the {face} "
    "face, and the readings shown include it. So the differences measure the Sun plus the "
    "albedo vector ({size} I_max: the Earth albedo layer draws it at the Sun ray's tip, and the "
    "sunlit ground it comes from in cyan): {tilt}."
)
ALBEDO_TILT = "the measured Sun is tilted {tilt_deg}°"
ALBEDO_NO_DIRECT_SUN = "no direct sunlight reaches the faces now"
# Under the viewer's albedo controls.
ALBEDO_CONTROL_NOTE = (
    "The simulated world's Earth albedo (a Lambertian sphere; 0.30 is the Earth's mean): the "
    "sunlit ground in view adds light to each face. The readings, the Sun vector and the "
    "estimate then include it; the Earth albedo layer (Display) draws it."
)

# Step 5 when the satellite has no eclipse within a day of the tour's time.
NO_ECLIPSE_NOTE = (
    "\n\n**{name} has no eclipse within a day** of {time} UTC: the Sun is {beta_deg}° above "
    "its orbit plane, and the Earth's shadow reaches an orbit this high only below {limit_deg}°."
)
OTHER_SATELLITE_NOTE = (
    " This step shows **{other}** instead, which has one; choose {name} under Satellite to go back."
)
NO_OTHER_SATELLITE_NOTE = " None of the loaded satellites has one either: paste another TLE."
