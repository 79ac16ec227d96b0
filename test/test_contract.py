# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The records of core.contract: the wire strings of docs/interfaces.md, round trips, errors."""

import dataclasses
import json
import math
from types import SimpleNamespace

from crawler_ros.core import params as schema
from crawler_ros.core.contract import (Coefficient, ContractError, CycleResult, GaitDescription,
                                       GaitSchedule, IdentifiedLaw, NextExperiment,
                                       pairs_dict, RunningSummary, SimulatorConfig, stamp_ns,
                                       status_pairs, TwinCycle)
from crawler_ros.core.schedule import Schedule
from hypothesis import given, settings, strategies as st
import pytest


def generator_document(**changes) -> dict:
    """Return the dict the gait generator writes, built as it builds it."""
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0, 'gait.cycles': 3})
    stroke = schema.build_stroke(params)
    document = {
        'type': stroke.kind, 'stroke': stroke.describe(),
        'params': {k: v for k, v in params.items() if k.split('.')[0] in ('body', 'gait')},
        'rate': params['gait.rate'], 'fast': False, 'epoch': 0, 'start_ns': 1765 * 10 ** 15,
        'first_cycle': 0, 'cycles': params['gait.cycles'], 'run': '1765000000000000000-42',
        'schedule': Schedule.of(stroke, params['gait.rate']).describe()}
    document.update(changes)
    return document


# -- /crawler/gait ------------------------------------------------------------------------

def test_the_gait_description_writes_the_generators_json_to_the_byte():
    document = generator_document()
    text = json.dumps(document, sort_keys=True)   # what /crawler/gait carries today
    gait = GaitDescription.from_json(text)
    assert gait.to_json() == text
    assert GaitDescription.from_dict(gait.to_dict()) == gait
    assert gait.kind == 'breathing' and gait.rate == 20.0 and gait.cycles == 3
    assert gait.schedule.period_ns == 1_000_000_000 and gait.schedule.offsets_ns[:2] == (
        0, 50_000_000)
    assert gait.params['gait.amplitude'] == schema.DEFAULTS['gait.amplitude']


def test_where_a_gait_ends_is_its_last_setpoint_or_none():
    period = 1_000_000_000
    gait = GaitDescription.from_dict(generator_document(start_ns=5 * period, first_cycle=2,
                                                        cycles=6))
    assert gait.end_ns() == 5 * period + 4 * period  # (cycles - first_cycle) periods on
    assert GaitDescription.from_dict(generator_document(cycles=0)).end_ns() is None


def test_a_partial_description_takes_the_defaults_a_reader_assumes():
    gait = GaitDescription.from_dict({'start_ns': 7, 'schedule': {'period_ns': 10,
                                                                  'offsets_ns': [0, 5]}})
    assert (gait.kind, gait.params, gait.epoch, gait.first_cycle, gait.cycles, gait.run,
            gait.fast) == ('', {}, 0, 0, 0, '', False)
    assert gait.end_ns() is None and gait.period_ns == 10


@pytest.mark.parametrize('text, words', [
    ('not json', 'not JSON'),
    ('[1, 2]', 'must be an object'),
    ('{"schedule": {"period_ns": 10, "offsets_ns": [0]}}', 'no start_ns'),
    ('{"start_ns": 0}', 'no schedule'),
    ('{"start_ns": "x", "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'start_ns must be an integer'),
    ('{"start_ns": 0.5, "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'start_ns must be an integer'),
    ('{"start_ns": true, "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'start_ns must be an integer'),
    ('{"start_ns": 0, "schedule": {"period_ns": 0, "offsets_ns": [0]}}',
     'period_ns must be > 0'),
    ('{"start_ns": 0, "schedule": {"period_ns": 10, "offsets_ns": []}}', 'must not be empty'),
    ('{"start_ns": 0, "schedule": {"period_ns": 10, "offsets_ns": [5, 0]}}', 'must increase'),
    ('{"start_ns": 0, "schedule": {"period_ns": 10, "offsets_ns": [0, 10]}}', 'must increase'),
    ('{"start_ns": 0, "schedule": {"period_ns": 10, "offsets_ns": 3}}', 'must be a list'),
    ('{"start_ns": 0, "schedule": [], "epoch": 0}', 'schedule must be an object'),
    ('{"start_ns": 0, "epoch": "1", "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'epoch must be an integer'),
    ('{"start_ns": 0, "fast": 1, "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'fast must be true or false'),
    ('{"start_ns": 0, "params": [], "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'params must be an object'),
    ('{"start_ns": 0, "cycles": -1, "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'must be >= 0'),
    ('{"start_ns": 0, "rate": NaN, "schedule": {"period_ns": 10, "offsets_ns": [0]}}',
     'rate must be finite'),
])
def test_a_malformed_gait_description_is_one_contract_error_naming_the_field(text, words):
    with pytest.raises(ContractError, match=words) as caught:
        GaitDescription.from_json(text)
    assert caught.value.args[0].startswith('gait description: ')
    assert isinstance(caught.value, ValueError)  # the readers' `except ValueError` holds


def test_a_schedule_is_checked_when_it_is_made_too():
    with pytest.raises(ContractError, match='period_ns must be > 0'):
        GaitSchedule(-1, (0,))
    assert GaitSchedule(10, [0, 3]).offsets_ns == (0, 3)  # a list becomes a tuple


# -- /crawler/config ----------------------------------------------------------------------

def test_the_simulator_config_round_trips_and_refuses_what_is_not_parameters():
    text = json.dumps({'body.length': 1.0, 'friction.tau_minus': 3.0, 'sim.fast': False},
                      sort_keys=True)
    config = SimulatorConfig.from_json(text)
    assert config.to_json() == text and config.params['friction.tau_minus'] == 3.0
    for bad in ('[]', '{"tau": 1}', 'nope'):
        with pytest.raises(ContractError, match='simulator config'):
            SimulatorConfig.from_json(bad)


# -- /crawler/progress --------------------------------------------------------------------

# A cycle as the estimator publishes it today (docs/interfaces.md, /crawler/progress)
PROGRESS_WIRE = [('cycle', '2'), ('t_start', '1.0'), ('t_end', '2.0'),
                 ('measured', '0.05000000000000002'), ('predicted', '0.05'),
                 ('abs_error', '2.0816681711721685e-17'), ('rel_error', '4.163336342344337e-16'),
                 ('regime', 'sliding'), ('equation', '(3.15)'), ('uncertainty', '-1.0'),
                 ('samples', '20'), ('identified_alpha', '0.75'), ('configured_alpha', '0.75')]


def test_a_cycle_result_reads_and_writes_todays_progress_strings():
    result = CycleResult.from_pairs(PROGRESS_WIRE, stamp_ns=2_000_000_000)
    assert result.uncertainty is None            # the wire's -1: unknown
    assert result.cycle == 2 and result.samples == 20 and result.stamp_ns == 2_000_000_000
    assert result.measured == 0.05000000000000002 and result.identified_beta is None
    assert result.to_pairs() == PROGRESS_WIRE
    assert result.message() == ('cycle 2: measured 0.05000000000000002 m, predicted 0.05 m, '
                                '(3.15)')
    assert CycleResult.from_pairs(dict(PROGRESS_WIRE), 2_000_000_000) == result


def test_a_cycle_result_writes_numbers_in_repr_precision_whatever_their_type():
    np = pytest.importorskip('numpy')
    values = dict(CycleResult.from_pairs(PROGRESS_WIRE).__dict__)
    values.update(measured=np.float64(0.1), samples=np.int64(7), uncertainty=1e-4)
    pairs = dict(CycleResult(**values).to_pairs())
    assert (pairs['measured'], pairs['samples'], pairs['uncertainty']) == ('0.1', '7', '0.0001')


def test_a_cycle_result_round_trips_through_json_with_unknown_as_null():
    result = CycleResult.from_pairs(PROGRESS_WIRE, stamp_ns=2_000_000_000)
    document = json.loads(result.to_json())
    assert document['uncertainty'] is None and document['stamp_ns'] == 2_000_000_000
    assert CycleResult.from_json(result.to_json()) == result
    infinite = CycleResult(**dict(result.__dict__, rel_error=math.inf))
    assert json.loads(infinite.to_json())['rel_error'] is None  # JSON has no inf
    assert CycleResult.from_json(infinite.to_json()).rel_error == math.inf
    assert dict(infinite.to_pairs())['rel_error'] == 'inf'


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(cycle=st.integers(1, 10 ** 9), times=st.tuples(finite, finite), values=st.tuples(
    finite, finite, finite, st.floats(0.0, allow_nan=False)), uncertainty=st.one_of(
    st.none(), st.floats(0.0, 1.0)), samples=st.integers(0, 10 ** 6),
    regime=st.text(), alpha=st.one_of(st.none(), finite))
def test_any_cycle_result_survives_the_wire_exactly(cycle, times, values, uncertainty,
                                                    samples, regime, alpha):
    result = CycleResult(cycle, *times, *values, regime, '(3.15)', uncertainty, samples,
                         identified_alpha=alpha, configured_alpha=alpha, stamp_ns=5)
    assert CycleResult.from_pairs(result.to_pairs(), stamp_ns=5) == result
    assert CycleResult.from_json(result.to_json()) == result


@pytest.mark.parametrize('change, words', [
    ({'cycle': '2.0'}, 'cycle must be an integer'),
    ({'measured': 'nan'}, 'measured must be finite'),
    ({'measured': 'inf'}, 'measured must be finite'),
    ({'predicted': 'x'}, 'predicted must be a number'),
    ({'samples': None}, 'must be strings'),
])
def test_a_malformed_progress_status_is_one_contract_error(change, words):
    values = dict(PROGRESS_WIRE, **change)
    with pytest.raises(ContractError, match=words) as caught:
        CycleResult.from_pairs(values)
    assert caught.value.args[0].startswith('crawler/progress: ')


def test_a_missing_or_repeated_key_is_named():
    with pytest.raises(ContractError, match='crawler/progress: no equation'):
        CycleResult.from_pairs([p for p in PROGRESS_WIRE if p[0] != 'equation'])
    with pytest.raises(ContractError, match='key cycle appears twice'):
        CycleResult.from_pairs(PROGRESS_WIRE + [('cycle', '3')])
    with pytest.raises(ContractError, match='not a .key, value. pair'):
        pairs_dict([('a', 'b', 'c')], 'crawler/progress')


def test_keys_a_record_does_not_know_are_ignored():
    result = CycleResult.from_pairs(PROGRESS_WIRE + [('future_key', 'x')])
    assert result.to_pairs() == PROGRESS_WIRE


# -- /crawler/summary ---------------------------------------------------------------------

SUMMARY_WIRE = [('n', '3'), ('mean', '0.05'), ('std', '1.2e-17'),
                ('standard_error', '6.9e-18'), ('predicted', '0.05'), ('mean_error', '0.0'),
                ('agrees', 'True'), ('cycle_reported', '3')]


def test_the_running_summary_reads_and_writes_todays_strings():
    summary = RunningSummary.from_pairs(SUMMARY_WIRE)
    assert summary.agrees is True and summary.n == 3 and summary.cycle_reported == 3
    assert summary.to_pairs() == SUMMARY_WIRE
    assert summary.message() == ('3 cycle(s): mean 0.05 m, std 1.2e-17 m, predicted 0.05 m: '
                                 'agrees')
    assert RunningSummary.from_json(summary.to_json()) == summary
    disagreeing = RunningSummary.from_pairs(dict(SUMMARY_WIRE, agrees='False'))
    assert disagreeing.agrees is False and disagreeing.message().endswith('does not agree')
    with pytest.raises(ContractError, match='agrees must be True or False'):
        RunningSummary.from_pairs(dict(SUMMARY_WIRE, agrees='true'))


# -- /crawler/twin/progress ---------------------------------------------------------------

def test_the_twin_cycle_reads_and_writes_todays_strings_and_the_run_json_row():
    wire = [('twin_cycle', '4'), ('twin_rms', '0.000101'), ('twin_samples', '80')]
    twin = TwinCycle.from_pairs(wire, stamp_ns=9)
    assert (twin.cycle, twin.rms, twin.samples, twin.stamp_ns) == (4, 0.000101, 80, 9)
    assert twin.to_pairs() == wire
    assert twin.message() == 'cycle 4: RMS deviation from the twin 0.000101 m'
    assert twin.to_dict() == {'cycle': 4, 'rms': 0.000101, 'samples': 80}
    assert TwinCycle.from_json(twin.to_json()) == TwinCycle(4, 0.000101, 80)
    with pytest.raises(ContractError, match='crawler/twin: no twin_rms'):
        TwinCycle.from_pairs(wire[:1])


# -- /crawler/identified and crawler identify --json --------------------------------------

def fitted_law() -> IdentifiedLaw:
    return IdentifiedLaw(
        'dry', 12, {'tau_minus': Coefficient(0.75, 0.7, 0.8),
                    'tau_plus': Coefficient(0.25, 0.2, 0.3)},
        residual_rms=1e-5, residuals=(1e-5, -1e-5),
        configured={'tau_minus': 0.75, 'tau_plus': 0.25, 'mu_minus': 0.0, 'mu_plus': 0.0},
        next_experiment=NextExperiment('tau_minus', 6, 'breathing', 0.2, 1.0, 0.01, 0.005))


def test_the_identified_law_writes_the_status_the_estimator_publishes():
    law = fitted_law()
    assert law.to_pairs() == [
        ('model', 'dry'), ('cycles', '12'), ('residual_rms', '1e-05'),
        ('tau_minus.value', '0.75'), ('tau_minus.low', '0.7'), ('tau_minus.high', '0.8'),
        ('tau_plus.value', '0.25'), ('tau_plus.low', '0.2'), ('tau_plus.high', '0.3'),
        ('tau_minus.configured', '0.75'), ('tau_plus.configured', '0.25'),
        ('mu_minus.configured', '0.0'), ('mu_plus.configured', '0.0')]
    assert law.message() == 'dry, 12 cycle(s): tau_minus 0.75 [0.7, 0.8], tau_plus 0.25 [0.2, 0.3]'
    read = IdentifiedLaw.from_pairs(law.to_pairs())
    # the status carries neither the residuals nor the next experiment
    assert read == IdentifiedLaw(law.model, law.cycles, law.law, law.residual_rms,
                                 configured=law.configured)
    assert list(read.law) == ['tau_minus', 'tau_plus']


def test_a_law_not_identifiable_yet_is_model_and_cycles_and_why():
    law = IdentifiedLaw('bingham', 2, reason='2 cycle(s) cannot fit 3 coefficient(s)')
    assert law.to_pairs() == [('model', 'bingham'), ('cycles', '2')]
    assert law.message() == ('bingham: not identifiable yet: 2 cycle(s) cannot fit 3 '
                             'coefficient(s)')
    assert IdentifiedLaw.from_pairs(law.to_pairs(), reason=law.reason) == law
    assert IdentifiedLaw.from_json(law.to_json()) == law


def test_the_identified_law_is_the_document_of_crawler_identify_json():
    law = fitted_law()
    document = law.to_dict()
    assert list(document) == ['model', 'law', 'cycles', 'residual_rms', 'residuals',
                              'next_experiment', 'configured']
    assert document['law']['tau_minus'] == {'value': 0.75, 'low': 0.7, 'high': 0.8}
    assert document['next_experiment'] == {
        'coefficient': 'tau_minus', 'cycles': 6, 'gait.type': 'breathing',
        'gait.amplitude': 0.2, 'gait.period': 1.0, 'sd_now': 0.01, 'sd_after': 0.005}
    assert IdentifiedLaw.from_json(law.to_json(indent=2)) == law
    plain = IdentifiedLaw('dry', 12, law.law, 1e-5, (1e-5,))
    assert plain.to_dict()['next_experiment'] == {} and 'configured' not in plain.to_dict()
    assert IdentifiedLaw.from_dict(plain.to_dict()) == plain
    with pytest.raises(ContractError, match='law.tau_minus must be an object'):
        IdentifiedLaw.from_dict(dict(document, law={'tau_minus': 0.75}))
    with pytest.raises(ContractError, match='crawler/identified: tau_minus.low must be a number'):
        IdentifiedLaw.from_pairs(dict(law.to_pairs(), **{'tau_minus.low': 'x'}))


def test_the_comparison_travels_whole_in_json_and_as_its_verdict_on_the_status():
    from crawler_ros.core.contract import Comparison, ModelScore, ModelTest, Separation
    comparison = Comparison(
        'dry and newtonian fit equally (...)', None, ('dry', 'newtonian'), 'stated', 1.0, 2,
        (ModelScore('dry', True, 1, 0.8, True), ModelScore('newtonian', True, 1, 0.8, True),
         ModelScore('bingham', False, reason='one rate')),
        (ModelTest('dry', 'newtonian', 'chi2', 0.0, 3.84, (1,), False),),
        Separation(('dry', 'newtonian'), False, 'no stroke can'))
    following = NextExperiment('tau_minus', 3, 'breathing', 0.3, 0.944, 0.01, 0.004,
                               uncertainty=3e-4, samples_per_cycle=80.5, peak_rate=0.998,
                               limits={'commands.max_rate': 1.0})
    law = dataclasses.replace(fitted_law(), comparison=comparison, next_experiment=following)
    assert IdentifiedLaw.from_json(law.to_json()) == law
    assert law.to_dict()['comparison']['equal'] == ['dry', 'newtonian']
    assert law.to_dict()['next_experiment']['limits'] == {'commands.max_rate': 1.0}
    assert law.to_pairs()[-3:] == [('comparison', comparison.verdict), ('preferred', ''),
                                   ('fit_equally', 'dry newtonian')]
    read = IdentifiedLaw.from_pairs(law.to_pairs())
    assert read.comparison == Comparison(comparison.verdict, None, ('dry', 'newtonian'))
    with pytest.raises(ContractError, match='comparison.tests.dof must be a list'):
        IdentifiedLaw.from_dict(dict(law.to_dict(), comparison=dict(
            comparison.to_dict(), tests=[dict(comparison.tests[0].to_dict(), dof=1)])))


# -- the message side ---------------------------------------------------------------------

def test_a_status_and_a_stamp_are_read_from_any_message_of_their_shape():
    status = SimpleNamespace(values=[SimpleNamespace(key=k, value=v) for k, v in PROGRESS_WIRE])
    assert status_pairs(status) == PROGRESS_WIRE
    assert stamp_ns(SimpleNamespace(sec=3, nanosec=250)) == 3_000_000_250
