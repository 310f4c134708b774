// The page's entry. An embed (`?embed=1`) waits its turn first (lazy.js): until its frame
// nears the viewport it shows its light first frame and loads nothing more, not even the
// playground's modules (app.js), whose loading and evaluation would cost its page's thread;
// the full page starts at once.
import { readUrl } from './url.js';
import { showWaiting, hideCover, whenNear, tellParent } from './lazy.js';
import { presetSentence } from './explain.js';
import { yieldToEventLoop } from './util.js';

/** The cover's name of the scenario a link asks for (before the core is loaded). */
function scenarioName(view) {
  const raw = new URL(location.href).searchParams.get('preset') ?? 'paper';
  const title = presetSentence(raw)?.split(' — ')[0] ?? 'a scenario of the link';
  return view.scenario ? `${title}, changed by the link` : title;
}

const view = readUrl(location.href);
if (view.embed) {
  showWaiting(scenarioName(view));
  tellParent();
  await whenNear(document.documentElement);
  hideCover();
  document.body.dataset.state = 'running';
  // A same-site embed shares its page's thread: the largest modules are evaluated first, each
  // in a task of its own, so that no one task of the start holds the page long.
  for (const leaf of ['./vendor/uPlot.esm.js', './views.js']) {
    await import(leaf);
    await yieldToEventLoop();
  }
}
const app = await import('./app.js');
await app.start(view);
