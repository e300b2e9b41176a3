// The operator console: the session flow (setup, imitation, fit and review,
// teleoperation trials), live traces and metrics. The server does the work; this page
// shows it and sends the operator's actions.
import './style.css';
import { connect, stats } from './socket.js';
import { Trace } from './traces.js';
import { firstGamepad, axesFor } from './gamepad.js';

const $ = (id) => document.getElementById(id);
const fmt = (v, d = 3) => (v === null || v === undefined || Number.isNaN(v) ? '–' : Number(v).toFixed(d));

let session = null;
let live = null;
let lastReviewKey = '';
let lastTrialsKey = '';
let lastAnswersKey = '';
let tlxSubscales = [];
const traceU = new Trace($('trace-u'));
const traceBody = new Trace($('trace-body'));

const send = connect('console', {
  status: (text, ok) => {
    $('conn').textContent = text;
    $('conn').className = `pill ${ok ? 'ok' : 'bad'}`;
  },
  session: onSession,
  state: onState,
  reply: (msg) => {
    if (msg.type === 'error') logLine(`✗ ${msg.action}: ${msg.message}`);
  },
});

const localLog = [];
function logLine(line) {
  localLog.push(line);
  if (localLog.length > 10) localLog.shift();
  renderLog();
}

let serverLog = [];
function renderLog() {
  $('log').textContent = [...serverLog, ...localLog].join('\n');
}

function onSession(msg) {
  const d = msg.defaults;
  const robotSel = $('robot');
  if (!robotSel.options.length) {
    for (const r of d.robots) robotSel.add(new Option(r, r, r === 'quadrotor', r === 'quadrotor'));
    $('source').value = d.source;
    buildTlxForm(d.tlx_subscales, d.tlx_pairs);
  }
  session = msg.session;
  serverLog = msg.log;
  renderLog();
  document.body.dataset.activity = msg.activity;
  if (session) {
    $('session-info').innerHTML = `<b>${session.participant}</b> · ${session.session} · robot <b>${session.robot}</b> (${session.dofs.join(', ')}) · source <code>${session.source}</code><br><span class="muted">folder ${session.folder}</span>` +
      (session.recording ? `<br>recording <code>${session.recording}</code>` : '');
    traceU.setNames(session.dofs);
    traceBody.setNames(session.features);
    renderReview(session);
    renderTrials(session);
    renderAnswers(session);
    $('gamepad-layout').textContent = `gamepad: ${session.gamepad.map((g, j) => `${session.dofs[j]} ${g.label}`).join(' · ')}`;
  }
  const ran = !!(session && session.trials.length);
  $('tlx-btn').disabled = !ran;
  $('pref-btn').disabled = !ran;
  const busy = msg.activity !== 'idle';
  $('setup-btn').disabled = busy;
  $('imitate-btn').disabled = busy || !session;
  $('fit-btn').disabled = busy || !session || !session.recording;
  $('trial-btn').disabled = busy || !session || (!session.chosen && $('condition').value === 'bomi');
  $('fit-status').textContent = msg.activity === 'fitting' ? 'fitting and cross-validating every method…' : '';
}

function renderReview(s) {
  const key = JSON.stringify([s.review && s.review.samples, s.chosen]);
  if (key === lastReviewKey) return;
  lastReviewKey = key;
  const r = s.review;
  if (!r) {
    $('r2').innerHTML = '';
    $('synergies').innerHTML = '';
    return;
  }
  let html = `<p class="muted">${r.samples} samples × ${r.features.length} body variables${r.missing_frames ? `, ${r.missing_frames} frames with missing segments dropped` : ''}. Cross-validated R² (clean / with noise); choose the interface:</p>`;
  html += '<table id="r2-table"><thead><tr><th></th><th>method</th><th>R² clean</th><th>R² noisy</th>' + r.dofs.map((d) => `<th>${d}</th>`).join('') + '</tr></thead><tbody>';
  for (const m of r.scores) {
    const chosen = m.method === s.chosen;
    html += `<tr class="${chosen ? 'chosen' : ''}"><td><input type="radio" name="method" value="${m.method}" ${chosen ? 'checked' : ''}></td><td>${m.method}</td><td>${fmt(m.clean.mean)}</td><td>${m.noisy ? fmt(m.noisy.mean) : '–'}</td>` +
      m.per_dof.map(([, c]) => `<td>${fmt(c.mean, 2)}</td>`).join('') + '</tr>';
  }
  html += '</tbody></table>';
  $('r2').innerHTML = html;
  for (const input of document.querySelectorAll('input[name=method]')) {
    input.addEventListener('change', () => send({ action: 'choose', method: input.value }));
  }
  let syn = '<h3>Synergies: each DoF\'s body variables (full weights; the reduced synergy keeps the dark ones)</h3>';
  r.synergies.forEach((full, j) => {
    const reduced = r.reduced[j];
    const kept = new Set(reduced ? reduced.kept : full.kept);
    const flag = (reduced && reduced.flag) || full.flag;
    syn += `<div class="syn"><b>${full.dof}</b> · explained variance ${fmt(full.explained_variance, 2)} · correlation ${fmt(full.correlation, 2)}${reduced ? ` · reduced keeps ${reduced.kept.length}/${r.features.length}` : ''}` +
      (flag ? `<div class="flag">⚑ ${flag}</div>` : '') + '<div class="bars">';
    const max = Math.max(...full.coefficients.map(Math.abs), 1e-9);
    full.coefficients.forEach((w, i) => {
      const cls = `bar ${w < 0 ? 'neg' : ''} ${kept.has(i) ? 'kept' : ''}`;
      syn += `<span>${r.features[i]}</span><div><div class="${cls}" style="width:${(100 * Math.abs(w)) / max}%"></div></div><span>${fmt(w, 2)}</span>`;
    });
    syn += '</div></div>';
  });
  $('synergies').innerHTML = syn;
}

function renderTrials(s) {
  const key = JSON.stringify(s.trials);
  if (key === lastTrialsKey) return;
  lastTrialsKey = key;
  $('trial-table').querySelector('tbody').innerHTML = s.trials
    .map((t, i) => `<tr><td>${i + 1}</td><td>${t.condition}</td><td>${t.completed ? 'yes' : 'no'}</td><td>${fmt(t.score, 2)} <span class="muted">${t.score_name}</span></td><td>${t.hits}/${t.targets}</td><td>${fmt(t.time_s, 1)}</td><td class="muted">${t.file}</td></tr>`)
    .join('');
}

// The NASA-TLX form, built from the server's subscales and pairs (bomi-core's order).
const TLX_WORDS = {
  mental: 'mental demand', physical: 'physical demand', temporal: 'temporal demand',
  performance: 'performance (0 good – 100 poor)', effort: 'effort', frustration: 'frustration',
};
function buildTlxForm(subscales, pairs) {
  tlxSubscales = subscales;
  $('tlx-ratings').innerHTML = subscales
    .map((n) => `<label>${TLX_WORDS[n] || n} <input id="tlx-${n}" type="number" min="0" max="100" step="5" value="50"></label>`)
    .join('');
  $('tlx-pairs').innerHTML = pairs
    .map(([a, b], k) => `<div><span class="muted">${k + 1}.</span><label><input type="radio" name="pair-${k}" value="${a}">${a}</label><label><input type="radio" name="pair-${k}" value="${b}">${b}</label></div>`)
    .join('');
  $('tlx-pairs').dataset.count = pairs.length;
}

function conditionsRun(s) {
  return [...new Set(s.trials.map((t) => t.condition))];
}

function fillSelect(sel, values) {
  const keep = sel.value;
  sel.innerHTML = '';
  for (const v of values) sel.add(new Option(v, v, false, v === keep));
}

function renderAnswers(s) {
  const key = JSON.stringify([s.answers, conditionsRun(s)]);
  if (key === lastAnswersKey) return;
  lastAnswersKey = key;
  fillSelect($('tlx-condition'), conditionsRun(s));
  fillSelect($('pref-condition'), conditionsRun(s));
  $('q-table').querySelector('tbody').innerHTML = s.answers
    .map((a) => `<tr><td>${a.questionnaire}</td><td>${a.condition ?? '–'}</td><td>${fmt(a.raw_tlx, 1)}</td><td>${fmt(a.weighted_tlx, 1)}</td><td>${a.preferred ?? '–'}</td></tr>`)
    .join('');
}

function onState(msg) {
  live = msg;
  const im = msg.imitation;
  if (im) {
    $('im-progress').value = im.t / im.duration;
    $('im-phase').textContent = `${im.phase} · rep ${im.rep + 1} · ${fmt(im.t, 1)} / ${fmt(im.duration, 0)} s · ${im.frames} frames`;
  }
  const t = im ? im.t : msg.trial ? msg.trial.t : null;
  if (t !== null && session) {
    traceU.push(t, msg.u);
    if (msg.body.length === session.features.length) traceBody.push(t, msg.body);
  }
  const tr = msg.trial;
  if (tr) {
    $('metrics').innerHTML = tr.calibrating
      ? 'calibrating: the participant stays at rest…'
      : `<b>${tr.condition}</b> · t = <b>${fmt(tr.t, 1)}</b> / ${fmt(tr.limit, 0)} s · target ${tr.target === null ? 'done' : tr.target + 1} · <b>${tr.hits}/${tr.targets}</b> · ${tr.summary}`;
  }
  $('shaper').textContent = msg.shaper ? `${msg.shaper}${msg.reason ? ` (${msg.reason})` : ''}${msg.real_sink ? ' · REAL ROBOT' : ''}` : '';
  $('shaper').className = `pill ${msg.shaper === 'armed' ? 'ok' : msg.shaper === 'failsafe' ? 'bad' : ''}`;
  $('arm-btn').disabled = !(msg.trial && msg.real_sink && msg.shaper !== 'armed');
  $('rate').textContent = `${fmt(stats.ratePerS, 0)} states/s · ${fmt(stats.latencyMs, 1)} ms`;
}

// The gamepad: during a gamepad trial, its axes go to the server every frame.
function pollGamepad() {
  const pad = firstGamepad();
  $('gamepad').textContent = pad ? `gamepad: ${pad.id.slice(0, 30)}` : 'no gamepad';
  if (pad && live && live.trial && live.trial.condition === 'remote' && session) {
    send({ action: 'gamepad', axes: axesFor(pad, session.gamepad) });
  }
  requestAnimationFrame(pollGamepad);
}
requestAnimationFrame(pollGamepad);

$('setup-btn').onclick = () => send({ action: 'setup', participant: $('participant').value, robot: $('robot').value, source: $('source').value });
$('imitate-btn').onclick = () => send({ action: 'imitate', speed: Number($('im-speed').value) || 1 });
$('stop-btn').onclick = () => send({ action: 'stop' });
$('fit-btn').onclick = () => send({ action: 'fit' });
$('trial-btn').onclick = () => send({ action: 'trial', condition: $('condition').value, speed: Number($('trial-speed').value) || 1 });
$('trial-stop-btn').onclick = () => send({ action: 'stop' });
$('arm-btn').onclick = () => send({ action: 'arm' });
$('disarm-btn').onclick = () => send({ action: 'disarm' });
$('tlx-weighted').onchange = () => { $('tlx-pairs').hidden = !$('tlx-weighted').checked; };
$('tlx-form').onsubmit = (ev) => {
  ev.preventDefault();
  const ratings = tlxSubscales.map((n) => {
    const v = $(`tlx-${n}`).valueAsNumber;
    return Number.isNaN(v) ? null : v;
  });
  const action = { action: 'tlx', condition: $('tlx-condition').value, ratings };
  if ($('tlx-weighted').checked) {
    const n = Number($('tlx-pairs').dataset.count);
    action.comparisons = Array.from({ length: n }, (_, k) => {
      const picked = document.querySelector(`input[name=pair-${k}]:checked`);
      return picked ? picked.value : null;
    });
  }
  send(action);
};
$('pref-btn').onclick = () => send({ action: 'preference', preferred: $('pref-condition').value });
$('condition').onchange = () => {
  $('trial-btn').disabled = document.body.dataset.activity !== 'idle' || !session || (!session.chosen && $('condition').value === 'bomi');
};
const token = new URLSearchParams(location.search).get('token');
if (token) $('participant-link').href = `/participant?token=${encodeURIComponent(token)}`;
