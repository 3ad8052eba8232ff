# Scenario tests of privauction-sim, numbered in the manner of chrony's test/simulation.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(SIM $<TARGET_FILE:privauction-sim>)
set(CHECK ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_json.py ${SIM})
set(CHECK_HELP ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_help.py)
set(INPUTS ${CMAKE_CURRENT_SOURCE_DIR}/inputs)

# Test NAME: privauction-sim with the arguments after REASON exits with code 2 and a one-line
# error containing REASON.
function(sim_refusal name reason)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DSIM=${SIM} "-DARGS=${ARGN}" "-DREASON=${reason}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit_2.cmake)
endfunction()

add_test(NAME sim.001_compare_5_parties_10000
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] <= 10" "d['count'] == 10000"
                 -- ops --op compare --parties 5 --count 10000 --json)
add_test(NAME sim.002_argmax_length_10
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] <= 4 * (8 + 1)"
                 -- ops --op argmax --parties 5 --count 200 --length 10 --json)
add_test(NAME sim.003_mul_one_round
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] == 1" "d['threshold'] == 3"
                 -- ops --op mul --parties 7 --count 5000 --seed 3 --json)
add_test(NAME sim.004_equal_interactive
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['randomness'] == 'interactive'"
                 -- ops --op equal --parties 4 --count 2000 --randomness interactive --json)
add_test(NAME sim.005_compare_explicit_threshold
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['threshold'] == 1"
                 -- ops --op compare --parties 6 --threshold 1 --count 500 --ell 16 --json)
add_test(NAME sim.006_argmax_many_parties
         COMMAND ${CHECK} "d['mismatches'] == 0"
                 -- ops --op argmax --parties 11 --count 20 --length 7 --json)

# Bad arguments: exit code 2 and a one-line error giving the reason ("ARGS => REASON").
foreach(bad
    "ops --op divide --parties 3 --count 1 --json => --op must be one of mul, compare"
    "ops --op mul --parties 3 --json => --count is required"
    "ops --op mul --parties x --count 1 --json => --parties: Value x not in range 0 to 1000"
    "ops --op mul --parties 3 --count 1 => --json is required"
    "ops --op mul --parties 2 --count 1 --json => t >= 1 needs N >= 3 parties"
    "ops --op compare --parties 3 --count 1 --ell 90 --json => --ell must be 2..62"
    "ops --op compare --parties 3 --count 1 --prime 2305843009213693951 --json => field too small for comparisons"
    "ops --op mul --parties 3 --count 1 --threshold 2 --json => cannot tolerate threshold t = 2"
    "ops --op mul --parties 3 --count 1 --json --bogus => The following argument was not expected: --bogus"
    "frobnicate => unknown command 'frobnicate'")
  string(REPLACE " => " ";" pair "${bad}")
  list(GET pair 0 bad_args)
  list(GET pair 1 reason)
  string(MAKE_C_IDENTIFIER "${bad_args}" name)
  separate_arguments(args UNIX_COMMAND "${bad_args}")
  sim_refusal(sim.bad_args.${name} "${reason}" ${args})
endforeach()
sim_refusal(sim.bad_args.no_command "A subcommand is required")
# Generated help: every command's, exit code 0.
add_test(NAME sim.help.main COMMAND ${CHECK_HELP} ${SIM} --help)
foreach(cmd ops auction party pki)
  add_test(NAME sim.help.${cmd} COMMAND ${CHECK_HELP} ${SIM} ${cmd} --help)
endforeach()

add_test(NAME sim.007_argmax_pairwise_fewer_rounds
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['rounds'] <= 13"
                 -- ops --op argmax-pairwise --parties 3 --count 50 --length 10 --json)

# The auction contract: assignment, iterations, rounds, traffic, reveals.
add_test(NAME sim.010_auction_bertsekas_3x3
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas)
add_test(NAME sim.011_auction_paper_sz_3x3
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json paper
                 --match schwartz-zippel --k 3)
add_test(NAME sim.012_auction_two_robots_one_helper
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/two_robots.json bertsekas --helpers 1)
add_test(NAME sim.013_auction_fixed_iterations
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas
                 --fixed-iterations 12)
# The plain forward auction and an eager switch to reverse iterations give the same optimum
# (check_auction.py checks the contract and the reference match), and the JSON reports them.
add_test(NAME sim.018_auction_tuning_variants
         COMMAND ${CHECK} "d['reference_match']" "d['bertsekas']['reverse_after'] == 1"
                 "d['bertsekas']['start_sweeps'] == 0" "d['bertsekas']['mean_start'] == False"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json
                 --reverse-after 1 --start-sweeps 0 --mean-start off --json)
add_test(NAME sim.019_auction_forward_only
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas
                 --reverse-after 0)
# The link model (core/include/privauction/link_model.h): bytes_total sums every party's
# bytes; modelled_s = rounds * RTT / 2 + bytes_total / bandwidth, at the default Wi-Fi link and
# at a given one; a link that is not one is a usage error.
add_test(NAME sim.022_auction_link_model
         COMMAND ${CHECK} "d['bytes_total'] >= 3 * d['bytes_per_party'] / 2"
                 "d['link'] == {'rtt_ms': 4.0, 'mbit': 50.0}"
                 "abs(d['modelled_s'] - (d['rounds'] * 0.002 + d['bytes_total'] * 8 / 50e6)) < 1e-9"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json --json)
add_test(NAME sim.023_auction_link_model_lan
         COMMAND ${CHECK} "d['link'] == {'rtt_ms': 0.5, 'mbit': 1000.0}"
                 "abs(d['modelled_s'] - (d['rounds'] * 0.00025 + d['bytes_total'] * 8 / 1e9)) < 1e-9"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json
                 --link-rtt-ms 0.5 --link-mbit 1000 --json)
# Protocol variants (cost_model.h): each chosen explicitly gives the reference's optimum, in
# process and over TLS, and the report names it; by default the cost model chooses (at N = 3 on
# Wi-Fi: all-to-all, all pairs, direct squares).
add_test(NAME sim.024_auction_lean_variants
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas
                 --relay king --argmax tournament --squares direct)
add_test(NAME sim.025_auction_lean_variants_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas --transport tls
                 --relay king --argmax tournament --squares direct)
# The king relay without PRSS deals its double sharings (Damgard-Nielsen): in process and over
# TLS, with direct squares (their zero sharings from the dealt pairs).
add_test(NAME sim.028_auction_king_dealt_doubles
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas
                 --randomness interactive --relay king --argmax tournament --squares direct)
add_test(NAME sim.029_auction_king_dealt_doubles_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas --transport tls
                 --randomness interactive --relay king --argmax all-pairs --squares direct)
# Every variant (relay x argmax x squares x randomness) over TLS on loopback, five robots: the
# reference's assignment and iteration count, the optimum, and only the expected reveals.
foreach(relay all-to-all king)
  foreach(argmax all-pairs tournament)
    foreach(squares reduced direct)
      foreach(randomness prss interactive)
        add_test(NAME sim.031_variants_over_tls.${relay}.${argmax}.${squares}.${randomness}
                 COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                         ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json bertsekas
                         --transport tls --relay ${relay} --argmax ${argmax}
                         --squares ${squares} --randomness ${randomness})
      endforeach()
    endforeach()
  endforeach()
endforeach()
add_test(NAME sim.026_auction_variants_report
         COMMAND ${CHECK} "d['reference_match']"
                 "d['variants']['relay'] == 'king' and d['variants']['argmax'] == 'tournament'"
                 "d['variants']['squares'] == 'direct' and d['variants']['chosen_by'] == 'options'"
                 "d['variants']['estimate_per_iteration']['comparisons'] > 0"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json
                 --relay king --argmax tournament --squares direct --json)
add_test(NAME sim.027_auction_variants_chosen
         COMMAND ${CHECK} "d['reference_match']" "d['variants']['chosen_by'] == 'cost model'"
                 "d['variants']['squares'] == 'direct'"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json --json)
# Direct squares on the all-to-all relay without PRSS: zero sharings from the engine's pool.
add_test(NAME sim.030_direct_squares_all_to_all_interactive
         COMMAND ${CHECK} "d['reference_match']" "d['randomness'] == 'interactive'"
                 "d['variants']['squares'] == 'direct'" "d['variants']['relay'] == 'all-to-all'"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json
                 --squares direct --relay all-to-all --randomness interactive --json)
# Committee mode (--committee C: the first C parties; --committee-ids): the robots outside only
# deal their rows and receive their tasks; in process and over TLS.
add_test(NAME sim.032_committee_first_three
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json bertsekas --committee 3)
add_test(NAME sim.033_committee_ids_with_helpers_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json bertsekas --helpers 2
                 --committee-ids 1,3,5,6,4 --transport tls)
add_test(NAME sim.034_committee_paper
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json paper --helpers 1
                 --committee-ids 0,2,5)
add_test(NAME sim.035_plan_only
         COMMAND ${CHECK} "d['plan_only']" "d['variants']['estimate_per_iteration']['rounds'] > 0"
                 "d['committee'] == [0, 1, 2]" "'assignment' not in d"
                 "'estimate_per_clean_up_iteration' not in d['variants']"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json
                 --committee 3 --plan-only --json)
# A rectangular shape also prices an iteration of the reverse clean-up (price wars only).
add_test(NAME sim.041_plan_only_rectangular_clean_up
         COMMAND ${CHECK} "d['plan_only']" "d['tasks'] == 6"
                 "d['variants']['estimate_per_clean_up_iteration']['rounds'] > 0"
                 "d['variants']['estimate_per_clean_up_iteration']['bytes_total'] > 0"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_by_six.json
                 --plan-only --json)
# --ell derived: the value range computed on shares below the ceiling (DeriveValueBits), as a
# daemon does for a submit without value_bits; opened once; the reference runs at the plain
# rule's range. All robots, committee mode over TLS (the proposal carries ell=derived), paper.
add_test(NAME sim.042_derived_value_range
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json bertsekas --ell derived)
add_test(NAME sim.043_derived_value_range_committee_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json bertsekas --helpers 1
                 --committee-ids 0,2,5 --transport tls --ell derived --ell-ceiling 12)
add_test(NAME sim.044_derived_value_range_paper
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json paper --ell derived)
sim_refusal(sim.045_derived_value_range_with_a_schedule_is_refused
            "--ell derived needs the default epsilon schedule"
            auction --input ${INPUTS}/three_robots.json --ell derived --theta 4 --json)
# The PRF choice (random.h, PrfKind): ChaCha20 in process (PRSS and interactive randomness, king
# relay with zero sharings) and over TLS (the proposal carries param.prf); the keystream counters.
add_test(NAME sim.036_auction_chacha20
         COMMAND ${CHECK} "d['reference_match']" "d['prf'] == 'chacha20'"
                 "d['prf_bytes_per_party'] > 0" "d['prg_bytes_per_party'] > 0"
                 "d['prf_bytes_total'] >= d['prf_bytes_per_party']"
                 "d['prg_bytes_total'] >= d['prg_bytes_per_party']"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/five_robots.json
                 --prf chacha20 --json)
add_test(NAME sim.037_auction_chacha20_interactive_king
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas --prf chacha20
                 --randomness interactive --relay king --squares direct)
add_test(NAME sim.038_auction_chacha20_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas --prf chacha20
                 --transport tls)
add_test(NAME sim.039_ops_chacha20
         COMMAND ${CHECK} "d['mismatches'] == 0" "d['prf'] == 'chacha20'"
                 "d['prf_bytes_per_party'] > 0"
                 -- ops --op compare --parties 5 --count 500 --prf chacha20 --json)
add_test(NAME sim.040_auction_default_prf_is_aes
         COMMAND ${CHECK} "d['reference_match']" "d['prf'] == 'aes'" "d['prf_bytes_per_party'] > 0"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json --json)
sim_refusal(sim.bad_args.prf_unknown "--prf: des not in {aes,chacha20}"
            ops --op mul --parties 3 --count 1 --prf des --json)
sim_refusal(sim.bad_args.committee_outside_the_fleet
            "committee member 3 is not one of the 3 parties"
            auction --input ${INPUTS}/three_robots.json --committee-ids 0,1,3 --json)
sim_refusal(sim.bad_args.committee_twice "committee members must be distinct"
            auction --input ${INPUTS}/five_robots.json --committee-ids 0,1,1 --json)
sim_refusal(sim.bad_args.committee_of_two "--committee"
            auction --input ${INPUTS}/five_robots.json --committee 2 --json)
sim_refusal(sim.bad_args.link_mbit_zero "link bandwidth must be more than 0"
            auction --input ${INPUTS}/three_robots.json --link-mbit 0 --json)
# The same contract over real TLS on loopback, plain and through delaying relays, with the link
# figures of the "tls" object.
add_test(NAME sim.014_auction_over_tls
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json bertsekas --transport tls)
add_test(NAME sim.015_auction_over_tls_with_delay
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_auction.py ${SIM}
                 ${CMAKE_CURRENT_SOURCE_DIR}/inputs/two_robots.json paper --helpers 1
                 --transport tls --delay-ms 1)
add_test(NAME sim.016_tls_link_figures
         COMMAND ${CHECK} "d['transport'] == 'tls'" "d['tls']['links'] == 3"
                 "d['tls']['handshake_ms']['max'] > 0" "d['tls']['one_way_delay_ms'] == 2"
                 "d['tls']['link_bytes_per_party'] >= d['bytes_per_party']"
                 "d['reference_match']"
                 -- auction --input ${CMAKE_CURRENT_SOURCE_DIR}/inputs/three_robots.json
                 --transport tls --delay-ms 2 --json)
# A fleet of separate processes (privauction-sim party) over TLS; one fails mid-auction (killed,
# stopped, or stuck with its links up) and every party that can must report the same abort
# within the bound of that failure (doc/threat-model.md, "Failures").
add_test(NAME sim.017_kill_one_party_process
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_kill.py ${SIM} kill)
add_test(NAME sim.018_stop_one_party_process
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_kill.py ${SIM} stop)
add_test(NAME sim.019_stalled_party_hits_the_progress_bound
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_kill.py ${SIM} stall)
set_tests_properties(sim.017_kill_one_party_process sim.018_stop_one_party_process
                     sim.019_stalled_party_hits_the_progress_bound PROPERTIES TIMEOUT 300)
# Four robot processes with every option at its default (CI), and ten: each process then has
# about a fifth of this 2-core machine, as on a slow single-board computer (minutes: `long`).
add_test(NAME sim.020_four_party_processes_with_defaults
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_kill.py ${SIM} defaults 4)
add_test(NAME sim.021_ten_party_processes_with_defaults
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_kill.py ${SIM} defaults 10)
# Issue 27: the cheating-party test hook at every phase, both relays, malicious mode: no wrong
# task, and every cheat that changed something ends in the integrity abort on every honest party.
add_test(NAME sim.050_test_cheat_every_phase
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_cheat.py ${SIM}
                 ${INPUTS}/five_robots.json)
set_tests_properties(sim.050_test_cheat_every_phase PROPERTIES PASS_REGULAR_EXPRESSION "PASS")
# The plan prices malicious mode exactly too (its checks' rounds and MACs), above semi-honest;
# a run's split by phase adds up to its totals.
add_test(NAME sim.051_plan_only_prices_malicious_mode
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_plan_security.py ${SIM}
                 ${INPUTS}/five_robots.json)
set_tests_properties(sim.051_plan_only_prices_malicious_mode PROPERTIES
                     PASS_REGULAR_EXPRESSION "PASS")
# Past 12 computing parties (5 robots and 8 helpers: no PRSS) malicious mode runs, verified, and
# gives the plaintext reference's assignment.
add_test(NAME sim.052_malicious_thirteen_parties
         COMMAND ${CHECK} "d['randomness'] == 'interactive'" "d['parties'] == 13"
                 "d['reference_match'] is True" "d['security'] == 'malicious'"
                 -- auction --input ${INPUTS}/five_robots.json --helpers 8 --security malicious
                 --json)
set_tests_properties(sim.020_four_party_processes_with_defaults PROPERTIES TIMEOUT 300)
set_tests_properties(sim.021_ten_party_processes_with_defaults PROPERTIES TIMEOUT 1800
                     LABELS long RUN_SERIAL TRUE)
# Two robots and no helper (t = 0), a ragged matrix, no tasks, not JSON, values outside --ell,
# an unknown algorithm, a missing file, ... ("ARGS => REASON", as above).
foreach(bad
    "auction --input @IN@/two_robots.json --json => add a helper peer"
    "auction --input @IN@/ragged.json --json => row 1 has 2 values, expected 3"
    "auction --input @IN@/empty_tasks.json --json => no tasks"
    "auction --input @IN@/not_json.txt --json => input is not valid JSON"
    "auction --input @IN@/three_robots.json --ell 4 --json => outside the signed 4-bit range"
    "auction --input @IN@/three_robots.json --algorithm greedy --json => --algorithm: greedy not in {bertsekas,paper}"
    "auction --input @IN@/three_robots.json --reverse-after 65 --json => --reverse-after: must be auto or an integer from 0 to 64"
    "auction --input @IN@/three_robots.json --start-sweeps 9 --json => --start-sweeps: must be auto or an integer from 0 to 8"
    "auction --input @IN@/three_robots.json --mean-start maybe --json => --mean-start: maybe not in {on,off}"
    "auction --input /nonexistent.json --json => cannot read input file '/nonexistent.json'"
    "auction --input @IN@/three_robots.json --transport carrier-pigeon --json => --transport: carrier-pigeon not in {memory,tls}"
    "auction --input @IN@/three_robots.json --delay-ms 5 --json => --delay-ms and --jitter-ms need --transport tls"
    "auction --input @IN@/three_robots.json --transport tls --delay-ms -1 --json => --delay-ms: needs a number from 0 to 10000, got '-1'"
    "auction --input @IN@/three_robots.json --transport tls --delay-ms lots --json => --delay-ms: needs a number from 0 to 10000, got 'lots'"
    "auction --input @IN@/two_robots.json --transport tls --json => add a helper peer"
    "auction --input @IN@/three_robots.json --algorithm paper --check-reference --transport tls --json => test hook reveal_perturbation is set"
    "auction --input @IN@/three_robots.json --k 0 --json => --k: Value 0 not in range 1 to 64"
    "party --fleet-dir /nonexistent --id p00 --listen-port 1 --peers p01=2 --input @IN@/three_robots.json --json => the fleet has 2 parties, the auction needs 3"
    "party --fleet-dir /tmp --id p00 --listen-port 0 --peers p01=2 --input @IN@/three_robots.json --json => --listen-port: Value 0 not in range 1 to 65535"
    "party --fleet-dir /tmp --id p00 --listen-port 5 --peers p01 --input @IN@/three_robots.json --json => --peers entries are ID=PORT, got 'p01'"
    "pki --ids p00 => --dir is required")
  string(REPLACE " => " ";" pair "${bad}")
  list(GET pair 0 bad_args)
  list(GET pair 1 reason)
  string(MAKE_C_IDENTIFIER "${bad_args}" name)
  string(REPLACE "@IN@" "${INPUTS}" bad_args "${bad_args}")
  separate_arguments(args UNIX_COMMAND "${bad_args}")
  sim_refusal(sim.bad_auction.${name} "${reason}" ${args})
endforeach()
