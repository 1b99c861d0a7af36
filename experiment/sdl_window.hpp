#pragma once
// The study app's SDL window with its OpenGL 3.3 context (RAII): full screen on the chosen
// display or windowed, vsync when the driver gives it, the refresh rate it reports.
#include <SDL.h>

#include <algorithm>
#include <string>

#include "core/error.hpp"
#include "experiment/study_app.hpp"

namespace natlab::experiment {

struct SdlVideo {
  SdlVideo() {
    if (SDL_InitSubSystem(SDL_INIT_VIDEO) != 0)
      throw Error(std::string("cannot start SDL video: ") + SDL_GetError());
  }
  ~SdlVideo() { SDL_QuitSubSystem(SDL_INIT_VIDEO); }
};

struct Window {
  SDL_Window* window = nullptr;
  SDL_GLContext context = nullptr;
  int width = 0, height = 0;
  bool vsync = false;
  double refresh_hz = 0;

  Window(const DisplayOptions& d, int samples) {
    for (int attempt = 0; attempt < 2 && !window; ++attempt) {
      SDL_GL_SetAttribute(SDL_GL_CONTEXT_PROFILE_MASK, SDL_GL_CONTEXT_PROFILE_CORE);
      SDL_GL_SetAttribute(SDL_GL_CONTEXT_MAJOR_VERSION, 3);
      SDL_GL_SetAttribute(SDL_GL_CONTEXT_MINOR_VERSION, 3);
      SDL_GL_SetAttribute(SDL_GL_DOUBLEBUFFER, 1);
      // Multisampling for the same anti-aliasing as the videos; retried without if refused.
      SDL_GL_SetAttribute(SDL_GL_MULTISAMPLEBUFFERS, attempt == 0 && samples > 0 ? 1 : 0);
      SDL_GL_SetAttribute(SDL_GL_MULTISAMPLESAMPLES, attempt == 0 ? samples : 0);
      int displays = SDL_GetNumVideoDisplays();
      if (d.display < 0 || (displays > 0 && d.display >= displays))
        throw Error(
            "--display " + std::to_string(d.display) + ": there " +
            (displays == 1 ? "is 1 display" : "are " + std::to_string(displays) + " displays") +
            " (0 = primary)");
      int index = std::clamp(d.display, 0, std::max(0, displays - 1));
      Uint32 flags = SDL_WINDOW_OPENGL | SDL_WINDOW_SHOWN;
      if (!d.windowed) flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
      window = SDL_CreateWindow("natlab", SDL_WINDOWPOS_CENTERED_DISPLAY(index),
                                SDL_WINDOWPOS_CENTERED_DISPLAY(index), d.width, d.height, flags);
      if (window) {
        context = SDL_GL_CreateContext(window);
        if (!context) {
          SDL_DestroyWindow(window);
          window = nullptr;
        }
      }
    }
    if (!window) throw Error(std::string("cannot open an OpenGL 3.3 window: ") + SDL_GetError());
    SDL_GL_GetDrawableSize(window, &width, &height);
    vsync = SDL_GL_SetSwapInterval(1) == 0;
    SDL_DisplayMode mode;
    if (SDL_GetWindowDisplayMode(window, &mode) == 0) refresh_hz = mode.refresh_rate;
    // Without a known refresh rate a swap interval means nothing: pace by the clock.
    if (refresh_hz <= 0) vsync = false;
    if (!d.windowed) SDL_ShowCursor(SDL_ENABLE);
  }
  ~Window() {
    if (context) SDL_GL_DeleteContext(context);
    if (window) SDL_DestroyWindow(window);
  }
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;
};

inline void* gl_loader(const char* name) { return SDL_GL_GetProcAddress(name); }

}  // namespace natlab::experiment
