# The checks of ROUNDS and OTHER shared by the scripts that time this
# build alternated with another (montecarlo.sh, merge-cli.sh); sourced, not
# run. `check_ab SCRIPT HINT` sets `rounds` (ROUNDS, default 3) or exits 2
# with one line naming the value: ROUNDS outside 1..=20, ROUNDS without
# OTHER (HINT says what to use instead), an OTHER that is not executable.
check_ab() {
    rounds="${ROUNDS-3}"
    if ! [[ "$rounds" =~ ^[0-9]+$ ]] || [ "$rounds" -lt 1 ] || [ "$rounds" -gt 20 ]; then
        echo "$1: ROUNDS = '$rounds' is not allowed: an integer in 1..=20" >&2
        exit 2
    fi
    if [ -n "${ROUNDS+x}" ] && [ -z "${OTHER+x}" ]; then
        echo "$1: ROUNDS = '$rounds' applies only with OTHER (the rounds alternate two builds); $2" >&2
        exit 2
    fi
    if [ -n "${OTHER+x}" ] && [ ! -x "${OTHER}" ]; then
        echo "$1: OTHER = '${OTHER}' is not an executable dualctl" >&2
        exit 2
    fi
}
