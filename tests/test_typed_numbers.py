"""No typed numbers: every digit in the chapters' prose is glued, math, a reference, or an allowed exception.

The chapters' Markdown (outside code cells) is scanned for digits after removing what may hold them:
glue roles and other roles (``{glue:text}`…```, ``{cite}``), math (``$…$``), inline code, link
targets, section numbers in headings, list markers, and references to the thesis's equations,
tables, figures, sections, chapters, exercises, roads, runs (X(i,j)) and this book's deviations.
What remains must be in :data:`ALLOWED` for its chapter, with the reason it is typed: a unit
conversion, a worked example's input, a description of the simulator's fixed geometry, and so on.
A number that is a result, or a thesis number that ``hcs_lib.thesis`` holds, is glued instead.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

CHAPTERS = Path(__file__).resolve().parents[1] / "chapters"

_ITEM = r"(?:[A-C]-?)?\d+(?:[-.–]\d+)*[a-z]?"
_MORE = rf"(?:\s*(?:\.\.|–|-|,|and|to|/|&|or)\s*{_ITEM})*"
#: References, which carry numbers that are names, not quantities.
REFERENCES = re.compile(rf"""(?x)
   (?:eqs?\.?|Eqs?\.?|equations?)\s*\(?{_ITEM}\)?{_MORE}
 | (?:Tables?|Figs?\.?|Figures?|[Ss]ections?|§|Algorithms?|[Rr]ules?|[Dd]eviations?|Exercises?)
   \s*{_ITEM}{_MORE}(?:\s*\([a-c]\))?
 | (?:Chapters?|Ch\.|Chs\.|App\.|Appendix|Appendices)\s*{_ITEM}{_MORE}
 | (?:roads?|runs?)\s*\#\d+(?:\s*(?:\.\.|–|,|and|to|/|or)\s*\#?\d+)*
 | \#\d+
 | \b[XOCv]\*?\(\d+,\s*\d+(?:,\s*\d+)?\) | λ\(\d+,\s*\d+\)
 | (?:19|20)\d\d(?:s)?\b
 | \[\d+(?:,\s*\d+)*\]
""")
NUMBER = re.compile(r"(?<![\w.])[-−]?\d[\d.,]*(?:\s?(?:%|[a-zA-Z/°²]+))?")


def prose(text: str) -> str:
    """The Markdown a reader reads as prose: code cells, math, roles, code and link targets removed."""
    text = re.sub(r"\A---\n.*?\n---\n", "", text, flags=re.S)
    text = re.sub(r"^```\{code-cell\}.*?^```\s*$", "", text, flags=re.S | re.M)
    text = re.sub(r"^```\{math\}.*?^```\s*$", "", text, flags=re.S | re.M)
    text = re.sub(r"^```[a-z]*\s*$.*?^```\s*$", "", text, flags=re.S | re.M)
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    text = re.sub(r"^:[a-z-]+:.*$", "", text, flags=re.M)            # directive options
    text = re.sub(r"^\(.*?\)=\s*$", "", text, flags=re.M)            # labels
    text = re.sub(r"^[:`]{3,}.*$", "", text, flags=re.M)             # directive fences
    text = re.sub(r"^#+ [A-C\d.]*", "#", text, flags=re.M)           # section numbers in headings
    text = re.sub(r"^\s*\d+\.\s", "", text, flags=re.M)              # numbered list markers
    text = re.sub(r"\{[a-z:-]+\}`[^`]*`", " ", text)                 # glue, cite, numref, ...
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"\$[^$\n]+\$", " ", text)
    text = re.sub(r"``.*?``|`[^`\n]*`", " ", text)
    return re.sub(r"\]\([^)]*\)", "]", text)


def typed_numbers(text: str) -> list:
    """Every number left in a chapter's prose, as the scanner reads it (with its unit, if any)."""
    flat = re.sub(r"\s+", " ", prose(text))              # a reference may break across lines
    return [m.group(0).rstrip(",.") for m in NUMBER.finditer(REFERENCES.sub(" ", flat))]


# Why a number may be typed (each entry of ALLOWED names one of these).
MACHINE = "the machine the Run time box's timings were measured on (book/timings.json)"
LABEL = "a label, not a quantity: a chapter's number in the map of the book"
SIM = "the simulator's, the roads' or the recorder's fixed design, described in words (hcs_lib.plant holds it)"
PROTO = ("a setting of the book's protocol or of the thesis's method, described in words where the method is "
         "explained (the library sets it; the chapter's code shows it)")
THESIS = "the thesis's or its sources' setting (cascor's defaults, the thesis's caps), quoted to explain the method"
DEF = "a constant of a definition or an identity (sigma = 1 for identical data, phi >= 0 is the gas)"
EXAMPLE = "an input an exercise or a worked example asks the reader to try"
COUNT = "a count the protocol fixes (3 roads x 12 unlabelled runs = 36, six subjects' 18 runs), beside its glued result"

#: The exceptions, per chapter: the number as the scanner reads it (with the word after it where that
#: tells which it is) -> why it is typed.  The comment is where it stands.
ALLOWED = {
    'appA_human_control_data': {
        '20 km': SIM,  # Curly, Moe, Groucho, Harpo and Zeppo — each drove the three 20 km   on
        '18 runs': COUNT,  # , after up to fifteen minutes of practice.   summarises the 18 runs an
        '2 cores': MACHINE,  # of your own and how a run is stored and loaded Measured on 2 cores by
        '10 m': SIM,  # gle is a weighted sum of the visual angles to a near point (10 m) and
        '0.2 s': SIM,  # f the driver's chosen line, perceived with a delay of about 0.2 s, pas
        '0.1 s': SIM,  # ne, perceived with a delay of about 0.2 s, passed through a 0.1 s neur
        '100 m': SIM,  # est of a braking envelope over the curvature visible in the 100 m hori
        '0': DEF,  # t. The φ panels show each driver's gas/brake switching (φ < 0: braking
        '1 m/s': EXAMPLE,  # equal? is the path length in metres; the run lasts seconds; 1 m/s is 2
        '2.23694 mi/h': EXAMPLE,  # the path length in metres; the run lasts seconds; 1 m/s is 2.23694 mi/
    },
    'appB_hmm_training': {
        '2 cores': MACHINE,  # s the likelihood, and how to use that as a test Measured on 2 cores by
        '10': PROTO,  # re. implements ( , the default, checked against hmmlearn to 10⁻⁹ in th
        '6': PROTO,  # wo runs Several sequences of unequal length from one random 6-state, 1
        '16': PROTO,  # everal sequences of unequal length from one random 6-state, 16-symbol
    },
    'appC_your_driving': {
        '2 cores': MACHINE,  # dels are, over test   and the s-curve grid of   Measured on 2 cores by
        '3 enough': THESIS,  # runs, on the input space with = . The thesis's   found K = 3 enough; t
        '0. On': DEF,  # pedal actions at random. ; a drive that lost it scores σ = 0. On avera
        '5 m': SIM,  # he s-curve grid of   the Ck model keeps of the cells within 5 m of the
        '250 samples': EXAMPLE,  # file, read it with , and read the messages. Cut a run with (250 sample
        '5 s': EXAMPLE,  # th , and read the messages. Cut a run with (250 samples are 5 s) and s
    },
    'ch01_introduction': {
        '2 cores': MACHINE,  # jects, and what that means for every comparison Measured on 2 cores by
        '0 is': DEF,  # rake switches per minute, below, the one with the most. φ > 0 is the g
        '0 the': DEF,  # ute, below, the one with the most. φ > 0 is the gas and φ < 0 the brak
        '2, App': LABEL,  # es | What the book computes | Library | |---|---|---|---| | 2, App. A
        '3': LABEL,  # input vectors, the virtual subjects and their   | , , , | | 3 | Cascad
        '4': LABEL,  # ariant, learning curves, a modern Adam baseline | , , , | | 4 | Contin
        '5': LABEL,  # unseen roads, stability profiles, an MLP baseline | , , | | 5 | The hy
        '6, App': LABEL,  # r cloning and the switched architecture beside it | , , | | 6, App. B
        '7': LABEL,  # lch checked against an independent implementation | , , | | 7 | σ tell
        '8': LABEL,  # experiments, real speakers (UCI Japanese Vowels), DTW | | | 8 | σ judg
        '9': LABEL,  # es, with the humans' own self-similarity as reference | | | 9 | Contri
        '0 exactly': EXAMPLE,  # agree. A switch is a change of sign of φ. Moments with φ = 0 exactly (
        '5 %': EXAMPLE,  # f the way along the road. Move the stretch (try starting at 5 % and at
        '60 %': EXAMPLE,  # long the road. Move the stretch (try starting at 5 % and at 60 % of th
    },
    'ch02_experimental_design': {
        '50 Hz': SIM,  # on limit, top speed, braking - why the integrator is RK4 at 50 Hz, mea
        '2 cores': MACHINE,  # drawn, and how a run becomes input vectors ( ) Measured on 2 cores by
        '0.5 m/s': SIM,  # n-ellipse factor is read as , the brakes fade to zero below 0.5 m/s so
        '0.003 rad': PROTO,  # linear bicycle model.** At small steering angles (here δ = 0.003 rad,
        '0.3 m/s²': SIM,  # odel.** At small steering angles (here δ = 0.003 rad, below 0.3 m/s² o
        '5..30 m/s': SIM,  # tled yaw rate agrees with the linear model to within % over 5..30 m/s.
        '30 m/s': SIM,  # At larger steering the tyres saturate. Holding the speed at 30 m/s wit
        '100 m': SIM,  # te. The peak steady lateral acceleration is m/s² ( g); on a 100 m curv
        '400 s': SIM,  # tes with the rear brakes carrying of the front force. After 400 s at f
        '−8 kN': SIM,  # hes m/s against the closed form m/s. Braking from 30 m/s at −8 kN the
        '20 s': SIM,  # m/s, never negative. **The integrator.** Drive the car for 20 s under
        '1 kHz': SIM,  # r random held controls and compare RK4 at 50 Hz with RK4 at 1 kHz (the
        '20 fine': PROTO,  # e RK4 at 50 Hz with RK4 at 1 kHz (the same control held for 20 fine st
        '1/': PROTO,  # . #The pedal constraint A human does not set φ freely: each 1/50 s he
        '50 s': SIM,  # #The pedal constraint A human does not set φ freely: each 1/50 s he ho
        '50 to': PROTO,  # mulation steps per second of wall-clock time here (it needs 50 to keep
        '100..200 m': SIM,  # mes, never steps. # Roads A road is a chain of straights of 100..200 m
        '20°': SIM,  # aights of 100..200 m and arcs of radius 100..200 m sweeping 20°..180°
        '0.4 and': PROTO,  # 180° ( . A curve is followed by a straight with probability 0.4 and by
        '10 m': SIM,  # secutive segments join with a continuous tangent. Roads are 10 m wide,
        '2 m': SIM,  # oin with a continuous tangent. Roads are 10 m wide, the car 2 m, the h
        '5 m': SIM,  # . We call the car off the road when its centre is more than 5 m from t
        '117 m': THESIS,  # e rules' constants. Road   begins with the s-curve of radii 117 m and
        '123 m': THESIS,  # onstants. Road   begins with the s-curve of radii 117 m and 123 m that
        '90°': SIM,  # ree of its radii: a straight, a right arc and a left arc of 90° each,
        '180°': SIM,  # d a left arc of 90° each, and a straight. Roads sweep up to 180° and s
        '15..40 m/s': THESIS,  # nges the behaviour in the regime the drivers use (speeds of 15..40 m/s
        '0.9 g': SIM,  # ansfer and saturating tyres; it understeers, saturates near 0.9 g, and
        '0.5. Are': EXAMPLE,  # above compares observed frequencies with the rule's 0.4 and 0.5. Are t
        '0.7 and': EXAMPLE,  # e rule: draw chains with a curve-to-straight probability of 0.7 and ch
    },
    'ch03_cascade_ndekf': {
        '2 cores': MACHINE,  # a network's size matters as much as the trainer Measured on 2 cores by
        '1000 training': PROTO,  # # The five problems ( ) - **(A)** the smooth map , on ( ): 1000 traini
        '1000 cross': PROTO,  # blems ( ) - **(A)** the smooth map , on ( ): 1000 training, 1000 cross
        '4000 evenly': PROTO,  # n,   test points. - **(B)** the non-smooth function of   on 4000 evenl
        '0': PROTO,  # e non-smooth function of   on 4000 evenly spaced points of [0, 20): 96
        '20': PROTO,  # on-smooth function of   on 4000 evenly spaced points of [0, 20): 968 /
        '968 /': PROTO,  # ooth function of   on 4000 evenly spaced points of [0, 20): 968 / 968
        '2500 /': PROTO,  # mic plant of   driven by uniform random input: sequences of 2500 / 250
        '5000 steps': PROTO,  # driven by uniform random input: sequences of 2500 / 2500 / 5000 steps.
        '0.2, b': PROTO,  # 5000 steps. - **(D), (E)** the Mackey-Glass series ( , a = 0.2, b = 0.
        '0.1': PROTO,  # ps. - **(D), (E)** the Mackey-Glass series ( , a = 0.2, b = 0.1, τ = 1
        '17': PROTO,  # D), (E)** the Mackey-Glass series ( , a = 0.2, b = 0.1, τ = 17): predi
        '200..699, validation': PROTO,  # , a = 0.2, b = 0.1, τ = 17): predict or from ; training t = 200..699,
        '1000..1499, test': PROTO,  # = 17): predict or from ; training t = 200..699, validation 1000..1499,
        '5000..5499. We': PROTO,  # r from ; training t = 200..699, validation 1000..1499, test 5000..5499
        '0.01 from': PROTO,  # 00..1499, test 5000..5499. We integrate it by RK4 with step 0.01 from
        '1.2': PROTO,  # rate it by RK4 with step 0.01 from the constant history x = 1.2 (delay
        '25 trials': PROTO,  # to predict. #   regenerated Protocols ( ): for (A) and (C), 25 trials
        '15 hidden': PROTO,  # tocols ( ): for (A) and (C), 25 trials of cascades grown to 15 hidden
        '15 trials': PROTO,  # er of sigmoidal and sinusoidal units. For (B), (D) and (E), 15 trials
        '50 units': THESIS,  # units. For (B), (D) and (E), 15 trials of cascades grown to 50 units a
        '60,000 epochs': PROTO,  # s's  ), the best *test* RMS reached in each trial; Fq up to 60,000 epo
        '10': PROTO,  # hed in each trial; Fq up to 60,000 epochs. NDEKF uses η_Q = 10⁻⁴, η_P
        '100 %': PROTO,  # un on that problem (a dash in  ). The axis is linear up to ±100 % and
        '150 NDEKF': PROTO,  # fixed architectures at full size: % of the time goes to Fk (150 NDEKF
        '36 units': COUNT,  # the time goes to Fk (150 NDEKF epochs on networks of up to 36 units pe
        '60,000 quickprop': PROTO,  # on networks of up to 36 units per layer) and % to Fq (up to 60,000 qui
        '1/': PROTO,  # its network are not given; ours starts from small weights (±1/√h beyon
        '0.35': THESIS,  # . - **Quickprop settings** are cascor's defaults (outputs ε 0.35, μ 2,
        '2, decay': THESIS,  # ickprop settings** are cascor's defaults (outputs ε 0.35, μ 2, decay 1
        '1': PROTO,  # r's defaults (outputs ε 0.35, μ 2, decay 10⁻⁴; candidates ε 1, μ 2; pa
        '2': PROTO,  # efaults (outputs ε 0.35, μ 2, decay 10⁻⁴; candidates ε 1, μ 2; patienc
        '8 epochs': PROTO,  # puts ε 0.35, μ 2, decay 10⁻⁴; candidates ε 1, μ 2; patience 8 epochs a
        '1 %': PROTO,  # μ 2, decay 10⁻⁴; candidates ε 1, μ 2; patience 8 epochs at 1 % / 3 %),
        '3 %': PROTO,  # decay 10⁻⁴; candidates ε 1, μ 2; patience 8 epochs at 1 % / 3 %), ε sc
        '500 epochs': THESIS,  # the number of patterns (and fan-in for candidates), at most 500 epochs
        '5,000 epochs': PROTO,  # q** stops once its best test RMS has not improved by 1 % in 5,000 epoc
        '0 and': EXAMPLE,  # Check the filter against an independent oracle: with η_Q = 0 and linea
    },
    'ch04_continuous_hcs': {
        '2 cores': MACHINE,  # cannot copy a driver's gas/brake switching ( ) Measured on 2 cores by
        '120': PROTO,  # econds for the one-unit model, minutes at full size for the 120-input
        '5 m': SIM,  # pared as in   ( ): every stretch where the car is more than 5 m off th
        '-1': PROTO,  # the second before it; each input and output is mapped onto [-1, 1]; th
        '1': PROTO,  # second before it; each input and output is mapped onto [-1, 1]; the pa
        '1/': PROTO,  # model drives through the controller interface of : at each 1/50 s step
        '50 s': SIM,  # odel drives through the controller interface of : at each 1/50 s step
        '20 km': SIM,  # Ck model with input space (  — that is inputs — drives the 20 km valid
        '0': PROTO,  # ne candidate unit, at most five epochs per phase, and η_Q = 0, η_P = 1
        '10': PROTO,  # ate unit, at most five epochs per phase, and η_Q = 0, η_P = 10⁻⁶ ( . A
        '10 %': PROTO,  # rs to the test error (right), counting a variation of up to 10 % of th
        '500 epochs': PROTO,  # space, eight candidate units of the pool of  , and at most 500 epochs
        '8 so': PROTO,  # patience of cascade-correlation, raised from its default of 8 so that
        '117 m': SIM,  # y Harpo's did, within s, at the s-curve that opens   (radii 117 m and
        '123 m': SIM,  # did, within s, at the s-curve that opens   (radii 117 m and 123 m; our
        '64 units': PROTO,  # perceptron by stochastic gradient: here two tanh layers of 64 units (
        '64': PROTO,  # of 64 units ( ), Adam (learning rate 10⁻³, mini-batches of 64), early
        '90°': SIM,  # straight, a right arc and a left arc of the same radius r (90° each),
        '90 m': SIM,  # e records the largest lateral offset through the curve, for 90 m ≤ r ≤
        '250 m': SIM,  # he largest lateral offset through the curve, for 90 m ≤ r ≤ 250 m and
        '20': PROTO,  # lateral offset through the curve, for 90 m ≤ r ≤ 250 m and 20 ≤ ≤ 100
        '100 mi/h': SIM,  # l offset through the curve, for 90 m ≤ r ≤ 250 m and 20 ≤ ≤ 100 mi/h (
        '150 m': SIM,  # model's largest offset it gives the tightest radius in the 150 m befor
        '50 m': SIM,  # s the tightest radius in the 150 m before it, and the speed 50 m befor
        '120 m': SIM,  # Of the models that lose  , do so in a bend of radius under 120 m that
        '100 m': SIM,  # ster than their subject did. Road  's tightest bends (about 100 m) are
        '0 a': PROTO,  # is's  : . # Learning convergence ( ) Under NDEKF with η_Q = 0 a linear
        '5 %': PROTO,  # r 's whole training and test halves. Linear Ck comes within 5 % of its
        '1 and': PROTO,  # kept within 5 m moves by up to points for linear Ck, for Ck+1 and for
        '2 %': PROTO,  # epoch ( ). Cq's hidden units end with a test RMS more than 2 % below l
        '3': PROTO,  # dels in . *The input representation matters little once k ≥ 3* — : the
        '3 by': PROTO,  # k ≥ 3* — : the worst lateral offset on   varies across k ≥ 3 by up to
        '3 rests': THESIS,  # lottery; the test RMS, which the thesis's argument for k ≥ 3 rests on,
        '500': PROTO,  # an of epochs before its patience ends it, well short of the 500-epoch
        '60 mi/h': EXAMPLE,  # scontinuous model of the pedal. #Exercises Start a model at 60 mi/h (2
        '26.8 m/s': EXAMPLE,  # us model of the pedal. #Exercises Start a model at 60 mi/h (26.8 m/s)
        '20 m': EXAMPLE,  # l's content, its road and v0). says when a run first strays 20 m, and
        '10 m': EXAMPLE,  # the median. Move the threshold to 5 m (the road's edge) and 10 m and s
        '1..4': EXAMPLE,  # d ( ). The forces one step can reach from φ are for actions 1..4 (gas)
        '5..8': EXAMPLE,  # ces one step can reach from φ are for actions 1..4 (gas) or 5..8 (brak
    },
    'ch05_discontinuous_hcs': {
        '1': THESIS,  # put vectors ζ(k) map to radically different next forces φ(k+1). The th
        '2 cores': MACHINE,  # random event with a predictable interval ( ,  ) Measured on 2 cores by
        '0': PROTO,  # ctions, codes and the posterior With the gas active (φ(k) ≥ 0) the dri
        '10': PROTO,  # ossible there; the book floors every emission vector at ρ = 10⁻⁴, as
        '0, and': PROTO,  # s. A subject who never eased off the gas would have P(A3) = 0, and   t
        '300 s': SIM,  # Ck model and the virtual human's own drive of  . The first 300 s of ea
        '5 m': SIM,  # del's continuously. "Off road" counts the time with |d_ξ| > 5 m (the r
        '10 m': SIM,  # y. "Off road" counts the time with |d_ξ| > 5 m (the road is 10 m wide)
        '4': PROTO,  # at a rate that has nothing to do with its human's ( , claim 4).   fire
        '20 km': SIM,  # hing to do with its human's ( , claim 4).   fired times per 20 km on a
        '64, softmax': PROTO,  # in today on the same data: a classifier (two tanh layers of 64, softma
        '0, one': DEF,  # fixed increments, two continuous pedal models (one for φ ≥ 0, one for
        '75 m': THESIS,  # e ( ) The thesis follows each human and his model through a 75 m strai
        '150 m': SIM,  # h human and his model through a 75 m straight followed by a 150 m radi
        '120°': SIM,  # s model through a 75 m straight followed by a 150 m radius, 120° turn
        '50 Hz': SIM,  # s happened after m steps with probability ( .   draws it at 50 Hz for
        '0.1 and': PROTO,  # er m steps with probability ( .   draws it at 50 Hz for p = 0.1 and 0.
        '0.05, and': PROTO,  # ps with probability ( .   draws it at 50 Hz for p = 0.1 and 0.05, and
        '90': PROTO,  # . The book drives both through the s-curve grid of   (radii 90–250 m,
        '250 m': SIM,  # he book drives both through the s-curve grid of   (radii 90–250 m, ini
        '20': PROTO,  # rough the s-curve grid of   (radii 90–250 m, initial speeds 20–100 mi/
        '100 mi/h': SIM,  # gh the s-curve grid of   (radii 90–250 m, initial speeds 20–100 mi/h):
        '20 road': PROTO,  # fewer free parameters, and a codebook not dominated by the 20 road inp
        '0, A': EXAMPLE,  # e four actions of the active pedal only (A1..A4 when φ(k) ≥ 0, A5..A8
        '0 and': EXAMPLE,  # our to zero. Move ε_s of 's model over a few values between 0 and twic
    },
    'ch06_model_validation': {
        '2 cores': MACHINE,  # aming, power spectra and vector quantisation (  Measured on 2 cores by
        '10': THESIS,  # models share one training error, : the thesis's "RMS" of × 10⁻³ is thi
        '6': PROTO,  # *summed* squared error (the mean-square root is smaller by √6). Their
        '0.3 kN': THESIS,  # e thesis asks Groucho to drive   with the pedal held at φ = 0.3 kN (ab
        '40 mi/h': SIM,  # Groucho to drive   with the pedal held at φ = 0.3 kN (about 40 mi/h),
        '1': THESIS,  # error is times smaller than Γ₁'s (thesis: times). Γ₂ is δ(k+1) = · [δ(
        '2': THESIS,  # n Γ₁'s (thesis: times). Γ₂ is δ(k+1) = · [δ(k), δ(k−1), δ(k−2)] (  has
        '1 for': DEF,  # s its own data's likelihood, then , σ is symmetric, and σ = 1 for iden
        '1, and': DEF,  # e arguments changes it by at most , identical data give σ = 1, and the
        '1 on': PROTO,  # and the single-state measure matches   to a relative . σ is 1 on the d
        '0 as': PROTO,  # iagonal, where the two coins are the same, and falls toward 0 as they
        '0 and': PROTO,  # istributions ( ) The two-state model λ(α) of   always emits 0 and 1 eq
        '1 equally': PROTO,  # utions ( ) The two-state model λ(α) of   always emits 0 and 1 equally
        '10,000 symbols': PROTO,  # its output comes in ever longer runs. For sequences of T = 10,000 symb
        '0': PROTO,  # values of α falls as they part. Between the coin toss (α = 0) and the
        '0.95': PROTO,  # n the coin toss (α = 0) and the most structured source (α = 0.95), σ i
        '0.01': PROTO,  # re-centring until the distortion falls by less than δ_VQ = 0.01 (0.001
        '0.001 after': PROTO,  # ntring until the distortion falls by less than δ_VQ = 0.01 (0.001 afte
        '32 quantiser': PROTO,  # d δ_VQ, beside the distortion each codebook size of the L = 32 quantis
        '16': PROTO,  # the Hamming-Fourier PSD, commands with the Walsh PSD, κ₁ = 16, κ₂ = 8,
        '8, L': PROTO,  # ing-Fourier PSD, commands with the Walsh PSD, κ₁ = 16, κ₂ = 8, L = 128
        '128': PROTO,  # rier PSD, commands with the Walsh PSD, κ₁ = 16, κ₂ = 8, L = 128) and f
        '8': PROTO,  # the Walsh PSD, κ₁ = 16, κ₂ = 8, L = 128) and fitted with an 8-state HM
        '0.95, and': EXAMPLE,  # sequences of that experiment, the coin toss (α = 0) and α = 0.95, and
        '4, random': EXAMPLE,  # are the two sets of sequences; `similarity(O1, O2, n_states=4, random_
        '128 codes': EXAMPLE,  # ier PSD instead, like the states, and count how many of the 128 codes
    },
    'ch07_human_to_human': {
        '2 cores': MACHINE,  # ople: nine speakers of the Japanese Vowels data Measured on 2 cores by
        '16 samples': PROTO,  # ourier PSD, the commands with the Walsh PSD, frames of κ₁ = 16 samples
        '0.32 s': SIM,  # the commands with the Walsh PSD, frames of κ₁ = 16 samples (0.32 s) ev
        '8, L': PROTO,  # he Walsh PSD, frames of κ₁ = 16 samples (0.32 s) every κ₂ = 8, L = 128
        '128 symbols': PROTO,  # h PSD, frames of κ₁ = 16 samples (0.32 s) every κ₂ = 8, L = 128 symbol
        '8 states': PROTO,  # s (0.32 s) every κ₂ = 8, L = 128 symbols, and HMMs of n_s = 8 states (
        '36 cases': COUNT,  # wn driver's labelled run ( . Three roads × twelve runs make 36 cases.
        '36': COUNT,  # ster), before the cells below read them: σ classifies ** of 36** runs
        '3 the': PROTO,  # for 's runs on roads against the road-# classes. With κ = 3 the Bayes
        '2': PROTO,  # 36. #Whole-run spectra ( ) Zero-pad each normalised run to 2¹⁶ samples
        '2 Hz': SIM,  # We average the normalised signals over half-second blocks (2 Hz) and u
        '1': PROTO,  # the unconstrained DTW distance with a Euclidean local cost. 1-NN DTW c
        '36 correctly': COUNT,  # istance with a Euclidean local cost. 1-NN DTW classifies of 36 correct
        '12 half': COUNT,  # odebook is trained on the first halves. σ classifies of the 12 half-se
        '0': PROTO,  # is first-run speed. Runs  ..  are driven at practice levels 0, ⅓, ⅔ an
        '64': PROTO,  # ls 0, ⅓, ⅔ and 1; Curly and Moe drive   once more. With L = 64 (fewer
        '12 LPC': PROTO,  # ories" is the UCI Japanese Vowels data (nine male speakers, 12 LPC cep
        '10 ms': PROTO,  # data (nine male speakers, 12 LPC cepstrum coefficients per 10 ms frame
        '270 training': PROTO,  # ale speakers, 12 LPC cepstrum coefficients per 10 ms frame, 270 traini
        '370 test': PROTO,  # LPC cepstrum coefficients per 10 ms frame, 270 training and 370 test u
        '4.0': PROTO,  # 70 training and 370 test utterances; shipped in under CC BY 4.0). Utte
        '7..29 frames': PROTO,  # est utterances; shipped in under CC BY 4.0). Utterances are 7..29 fram
        '12': PROTO,  # 7..29 frames long, too short for spectral framing, so each 12-dimensio
        '8': THESIS,  # d vector-quantised directly (unity transform, L = 64), with 8-state HM
        '9 test': COUNT,  # equences, against each speaker's training set. σ assigns of 9 test set
        '36 and': COUNT,  # g similarity with the right one; Δσ (  averages it over all 36 and tak
        '16': THESIS,  # amples quantised one by one (κ₁ = κ₂ = 1), or raw frames of 16 (κ₁ = 2
        '18 runs': COUNT,  # (a different seed drives a different, equally valid set of 18 runs). W
        '36. The': COUNT,  # als and seeds of  ): ; σ's worst count over all seeds is of 36. The ri
        '36 runs': COUNT,  # a simple Gaussian classifier: . #Exercises σ classifies of 36 runs cor
        '36 guesses': EXAMPLE,  # hey agree. is P(at least n of 36). For the simulation, draw 36 guesses
        '1/': EXAMPLE,  # n as correct only if the best wrong σ is at most a fraction 1/(1 + m)
        '5 %': EXAMPLE,  # s at most a fraction 1/(1 + m) of the right one, for m = 0, 5 %, 10 %
        '10 %': EXAMPLE,  # most a fraction 1/(1 + m) of the right one, for m = 0, 5 %, 10 % and 2
        '25 %': EXAMPLE,  # action 1/(1 + m) of the right one, for m = 0, 5 %, 10 % and 25 %. How
        '36 fall': COUNT,  # , for m = 0, 5 %, 10 % and 25 %. How fast does the count of 36 fall? r
        '0 you': EXAMPLE,  # row (best wrong σ over the right one) and Δσ of  . With m = 0 you shou
        '8 samples': EXAMPLE,  # aining utterances. Why does the code refuse? Try a frame of 8 samples,
    },
    'ch08_human_to_model': {
        '2 cores': MACHINE,  # s the model's stability against its resemblance Measured on 2 cores by
        '0, as': DEF,  # that loses the road, straying m from the median, scores σ = 0, as in
        '4': PROTO,  # t it responds to. The simplest fidelity figures of   (claim 4) are the
        '1 to': THESIS,  # the hybrid models directly with their human, as k goes from 1 to . The
        '0': DEF,  # σ over the drives and HMM seeds (a lost drive counts as σ = 0). The sm
        '0 and': PROTO,  # ives and Ck drives (of each) lose  . Each lost drive scores 0 and pull
        '0 in': EXAMPLE,  # model with its own human. A model that lost the road scores 0 in both.
        '0.02 if': EXAMPLE,  # ores 0 in both. Double ε_s of 's hybrid model (or set it to 0.02 if th
    },
    'ch09_conclusion': {
        '2 cores': MACHINE,  # e, and what limits how soon it notices a change Measured on 2 cores by
        '1': PROTO,  # ve say which criterion each comparison used. # Future work (1): refini
        '2': PROTO,  # same model after SPSA (its best replicate). # Future work (2): σ as an
        '8': PROTO,  # A shorter window reacts sooner but scores more noisily (an 8-state HMM
        '128 symbols': PROTO,  # reacts sooner but scores more noisily (an 8-state HMM over 128 symbols
        '3': PROTO,  # use and cites auto-regressive models for it. # Future work (3): virtua
        '50': EXAMPLE,  # #Exercises The optimisation shaped the steering on arcs of 50–75 m. Sc
        '75 m': EXAMPLE,  # xercises The optimisation shaped the steering on arcs of 50–75 m. Scor
    },
}



def test_the_scanner_finds_a_typed_number_and_skips_glue_math_and_references():
    text = ("We fit 12 models ({glue:text}`n_models`), in $n_s = 8$ states, by eq 6-15 and Table 8-1 on "
            "road #5 for X(1,2) (section 3.4.1; Figs 4-1,\n4-2, 4-3).\n\n```{code-cell} ipython3\nx = 99\n```\n")
    assert typed_numbers(text) == ["12 models"]


@pytest.mark.parametrize("chapter", sorted(p.stem for p in CHAPTERS.glob("*.md")))
def test_every_typed_number_is_an_allowed_exception(chapter):
    found = set(typed_numbers((CHAPTERS / f"{chapter}.md").read_text()))
    allowed = ALLOWED.get(chapter, {})
    new = sorted(found - set(allowed))
    assert not new, (f"{chapter}: numbers typed into the prose: {new}. Glue them ({{glue:text}}) from the "
                     "computation or hcs_lib.thesis, or, if a number is not a result (a unit, a setting "
                     "described in words), add it to ALLOWED with its reason")
    stale = sorted(set(allowed) - found)
    assert not stale, f"{chapter}: ALLOWED lists numbers the chapter no longer types: {stale}; remove them"
