// Choosing the current site: kept in the page address (?site=ID) so a link opens the same
// site, and remembered for the next visit.

import { api } from './api.js';
import { html } from './format.js';

const STORAGE_KEY = 'tagsight.site';

export function rememberedSiteId() {
  const fromUrl = new URLSearchParams(location.search).get('site');
  if (fromUrl) return fromUrl;
  try {
    return localStorage.getItem(STORAGE_KEY);
  } catch {
    return null;
  }
}

export function rememberSiteId(id) {
  const url = new URL(location.href);
  url.searchParams.set('site', String(id));
  history.replaceState(null, '', url);
  try {
    localStorage.setItem(STORAGE_KEY, String(id));
  } catch {
    // Private browsing may refuse storage; the address still carries the site.
  }
  for (const link of document.querySelectorAll('a[data-keep-site]')) {
    const target = new URL(link.href, location.href);
    target.searchParams.set('site', String(id));
    link.href = target.pathname + target.search;
  }
}

/**
 * Fills `select` with the sites and calls `onChange(site)` for the chosen one (also once at
 * start when a site exists). Returns a function that reloads the list and selects an id.
 */
export function siteChooser(select, onChange) {
  let sites = [];
  const choose = (id) => {
    const site = sites.find((candidate) => String(candidate.id) === String(id));
    if (!site) return;
    select.value = String(site.id);
    rememberSiteId(site.id);
    onChange(site);
  };
  select.addEventListener('change', () => choose(select.value));
  const reload = async (selectId = null) => {
    sites = await api.sites();
    const previous = selectId ?? (select.value || rememberedSiteId());
    select.replaceChildren(
      ...(sites.length === 0 ? [html('option', { value: '' }, 'No sites yet')] : []),
      ...sites.map((site) => html('option', { value: String(site.id) }, site.name)),
    );
    select.disabled = sites.length === 0;
    const wanted = sites.find((site) => String(site.id) === String(previous));
    if (wanted) choose(wanted.id);
    else if (sites.length > 0) choose(sites[0].id);
    else onChange(null);
    return sites;
  };
  return reload;
}
