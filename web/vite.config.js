// Two pages: the operator console (index.html) and the participant display.
import { resolve } from 'node:path';
import { defineConfig } from 'vite';

export default defineConfig({
  base: '/',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    chunkSizeWarningLimit: 1000,
    rollupOptions: {
      input: {
        console: resolve(import.meta.dirname, 'index.html'),
        participant: resolve(import.meta.dirname, 'participant.html'),
      },
    },
  },
});
