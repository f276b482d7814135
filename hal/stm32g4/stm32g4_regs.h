/* STM32G474 register map: our own header, written from the facts in ST's
 * reference manual RM0440 (rev. 8), "STM32G4 Series advanced Arm-based
 * 32-bit MCUs", and ARM's ARMv7-M Architecture Reference Manual (DDI 0403)
 * for the core peripherals (SCB, NVIC, DWT). No vendor code is copied.
 * Section numbers in the comments are RM0440's.
 *
 * Base addresses come from SMA_BASE_<PERIPH> macros. On the target they are
 * the memory-map addresses (RM0440 2.2.2, table 4); host tests define
 * SMA_HAL_FAKE and the bases become the addresses of RAM copies of each
 * peripheral's registers (tests/fakes/fake_regs.h). No function pointers.
 */
#ifndef STM32G4_REGS_H
#define STM32G4_REGS_H

#include <stddef.h>
#include <stdint.h>

#ifdef SMA_HAL_FAKE
#include "fake_regs.h" /* defines every SMA_BASE_* and SMA_HAL_POLL() */
#else
/* RM0440 table 4 (memory map and peripheral register boundary addresses). */
#define SMA_BASE_TIM2 0x40000000UL
#define SMA_BASE_TIM4 0x40000800UL
#define SMA_BASE_IWDG 0x40003000UL
#define SMA_BASE_FDCAN1 0x40006400UL
#define SMA_BASE_FDCAN_CFG 0x40006500UL /* FDCAN_CKDIV (44.4.23) */
#define SMA_BASE_PWR 0x40007000UL
#define SMA_BASE_SRAMCAN 0x4000A400UL   /* FDCAN1 message RAM (44.3.3) */
#define SMA_BASE_RCC 0x40021000UL
#define SMA_BASE_FLASH 0x40022000UL
#define SMA_BASE_GPIOA 0x48000000UL
#define SMA_BASE_GPIOB 0x48000400UL
#define SMA_BASE_GPIOC 0x48000800UL
#define SMA_BASE_ADC1 0x50000000UL
#define SMA_BASE_ADC2 0x50000100UL
#define SMA_BASE_ADC12_COMMON 0x50000300UL
#define SMA_BASE_DAC1 0x50000800UL
/* ARMv7-M ARM B3.2 (SCB), B3.4 (NVIC), C1.8 (DWT), C1.6.5 (DEMCR). */
#define SMA_BASE_SCB 0xE000ED00UL
#define SMA_BASE_NVIC 0xE000E100UL
#define SMA_BASE_DWT 0xE0001000UL
#define SMA_BASE_DEMCR 0xE000EDFCUL
#define SMA_HAL_POLL() ((void)0)
#endif

#define SMA_REG(type, base) ((type *)(uintptr_t)(base))

/* ---- RCC (RM0440 7.4) ---- */
typedef struct {
    volatile uint32_t CR;        /* 0x00 */
    volatile uint32_t ICSCR;     /* 0x04 */
    volatile uint32_t CFGR;      /* 0x08 */
    volatile uint32_t PLLCFGR;   /* 0x0C */
    uint32_t r10[2];
    volatile uint32_t CIER;      /* 0x18 */
    volatile uint32_t CIFR;      /* 0x1C */
    volatile uint32_t CICR;      /* 0x20 */
    uint32_t r24;
    volatile uint32_t AHB1RSTR;  /* 0x28 */
    volatile uint32_t AHB2RSTR;  /* 0x2C */
    volatile uint32_t AHB3RSTR;  /* 0x30 */
    uint32_t r34;
    volatile uint32_t APB1RSTR1; /* 0x38 */
    volatile uint32_t APB1RSTR2; /* 0x3C */
    volatile uint32_t APB2RSTR;  /* 0x40 */
    uint32_t r44;
    volatile uint32_t AHB1ENR;   /* 0x48 */
    volatile uint32_t AHB2ENR;   /* 0x4C */
    volatile uint32_t AHB3ENR;   /* 0x50 */
    uint32_t r54;
    volatile uint32_t APB1ENR1;  /* 0x58 */
    volatile uint32_t APB1ENR2;  /* 0x5C */
    volatile uint32_t APB2ENR;   /* 0x60 */
    uint32_t r64[9];
    volatile uint32_t CCIPR;     /* 0x88 */
    uint32_t r8c;
    volatile uint32_t BDCR;      /* 0x90 */
    volatile uint32_t CSR;       /* 0x94 */
} rcc_regs_t;
#define RCC SMA_REG(rcc_regs_t, SMA_BASE_RCC)
#define RCC_CR_HSION (1UL << 8)
#define RCC_CR_HSIRDY (1UL << 10)
#define RCC_CR_HSEON (1UL << 16)
#define RCC_CR_HSERDY (1UL << 17)
#define RCC_CR_HSEBYP (1UL << 18)
#define RCC_CR_CSSON (1UL << 19)
#define RCC_CR_PLLON (1UL << 24)
#define RCC_CR_PLLRDY (1UL << 25)
#define RCC_CFGR_SW_Pos 0U      /* 01 HSI16, 10 HSE, 11 PLL */
#define RCC_CFGR_SWS_Pos 2U
#define RCC_CFGR_HPRE_Pos 4U    /* 0000 /1, 1000 /2 */
#define RCC_CFGR_PPRE1_Pos 8U
#define RCC_CFGR_PPRE2_Pos 11U
#define RCC_PLLCFGR_PLLSRC_HSE 3UL /* bits 1:0 */
#define RCC_PLLCFGR_PLLM_Pos 4U    /* M = PLLM + 1 */
#define RCC_PLLCFGR_PLLN_Pos 8U    /* N = PLLN, 8..127 */
#define RCC_PLLCFGR_PLLREN (1UL << 24)
#define RCC_PLLCFGR_PLLR_Pos 25U   /* 00 = /2 */
#define RCC_AHB2ENR_GPIOAEN (1UL << 0)
#define RCC_AHB2ENR_GPIOBEN (1UL << 1)
#define RCC_AHB2ENR_GPIOCEN (1UL << 2)
#define RCC_AHB2ENR_ADC12EN (1UL << 13)
#define RCC_AHB2ENR_DAC1EN (1UL << 16)
#define RCC_APB1ENR1_TIM2EN (1UL << 0)
#define RCC_APB1ENR1_TIM4EN (1UL << 2)
#define RCC_APB1ENR1_FDCANEN (1UL << 25)
#define RCC_APB1ENR1_PWREN (1UL << 28)
#define RCC_CCIPR_FDCANSEL_Pos 24U /* 00 HSE, 01 PLLQ, 10 PCLK1 */
#define RCC_CCIPR_ADC12SEL_Pos 28U /* 10 system clock */
#define RCC_CSR_LSION (1UL << 0)
#define RCC_CSR_LSIRDY (1UL << 1)
#define RCC_CSR_RMVF (1UL << 23)
#define RCC_CSR_PINRSTF (1UL << 26)
#define RCC_CSR_SFTRSTF (1UL << 28)
#define RCC_CSR_IWDGRSTF (1UL << 29)

/* ---- FLASH (RM0440 3.7: 3.7.1 ACR, table 9 wait states; 3.7.3 KEYR,
 * 3.7.5 SR, 3.7.6 CR, 3.7.7 ECCR, 3.7.8 OPTR) ---- */
typedef struct {
    volatile uint32_t ACR;     /* 0x00 */
    volatile uint32_t PDKEYR;  /* 0x04 */
    volatile uint32_t KEYR;    /* 0x08 */
    volatile uint32_t OPTKEYR; /* 0x0C */
    volatile uint32_t SR;      /* 0x10 */
    volatile uint32_t CR;      /* 0x14 */
    volatile uint32_t ECCR;    /* 0x18 */
    uint32_t r1c;
    volatile uint32_t OPTR;    /* 0x20 */
} flash_regs_t;
#define FLASH SMA_REG(flash_regs_t, SMA_BASE_FLASH)
#define FLASH_ACR_LATENCY_Msk 0xFUL
#define FLASH_ACR_PRFTEN (1UL << 8)
#define FLASH_ACR_ICEN (1UL << 9)
#define FLASH_ACR_DCEN (1UL << 10)
#define FLASH_ACR_ICRST (1UL << 11)
#define FLASH_ACR_DCRST (1UL << 12)
/* KEYR unlock sequence (RM0440 3.3.5 "Unlocking the Flash memory"). */
#define FLASH_KEY1 0x45670123UL
#define FLASH_KEY2 0xCDEF89ABUL
#define FLASH_SR_EOP (1UL << 0)
#define FLASH_SR_OPERR (1UL << 1)
#define FLASH_SR_PROGERR (1UL << 3)
#define FLASH_SR_WRPERR (1UL << 4)
#define FLASH_SR_PGAERR (1UL << 5)
#define FLASH_SR_SIZERR (1UL << 6)
#define FLASH_SR_PGSERR (1UL << 7)
#define FLASH_SR_MISERR (1UL << 8)
#define FLASH_SR_FASTERR (1UL << 9)
#define FLASH_SR_RDERR (1UL << 14)
#define FLASH_SR_OPTVERR (1UL << 15)
#define FLASH_SR_BSY (1UL << 16)
/* Every rc_w1 error flag of a program or erase operation. */
#define FLASH_SR_ERRORS (FLASH_SR_OPERR | FLASH_SR_PROGERR | FLASH_SR_WRPERR | \
                         FLASH_SR_PGAERR | FLASH_SR_SIZERR | FLASH_SR_PGSERR |  \
                         FLASH_SR_MISERR | FLASH_SR_FASTERR | FLASH_SR_RDERR |  \
                         FLASH_SR_OPTVERR)
#define FLASH_CR_PG (1UL << 0)
#define FLASH_CR_PER (1UL << 1)
#define FLASH_CR_MER1 (1UL << 2)
#define FLASH_CR_PNB_Pos 3U
#define FLASH_CR_PNB_Msk (0x7FUL << 3) /* 7 bits: 128 pages per bank (DBANK = 1) */
#define FLASH_CR_BKER (1UL << 11)
#define FLASH_CR_MER2 (1UL << 15)
#define FLASH_CR_STRT (1UL << 16)
#define FLASH_CR_FSTPG (1UL << 18)
#define FLASH_CR_EOPIE (1UL << 24)
#define FLASH_CR_LOCK (1UL << 31)
#define FLASH_OPTR_DBANK (1UL << 22) /* 1: dual bank, 2 KB pages */
/* Main flash memory (RM0440 2.2.2, table 4; 3.3.1). Host tests map it onto
 * a RAM array of the fake (tests/hal/test_flash_stm32g4.c). */
#ifdef SMA_HAL_FAKE
extern uint8_t fake_flash_array[];
#define SMA_BASE_FLASH_MEM ((uintptr_t)&fake_flash_array[0])
#else
#define SMA_BASE_FLASH_MEM 0x08000000UL
#endif

/* The 96-bit unique device ID: three read-only words in the system memory
 * area, factory programmed (RM0440 "Device electronic signature", "Unique
 * device ID register (96 bits)"). Target only: no host test reads it. */
#ifndef SMA_HAL_FAKE
#define SMA_BASE_UID 0x1FFF7590UL
#endif

/* ---- PWR (RM0440 6.4.1 CR1, 6.4.19 CR5) ---- */
typedef struct {
    volatile uint32_t CR1;    /* 0x00 */
    uint32_t r04[4];
    volatile uint32_t SR2;    /* 0x14: VOSF bit 10 */
    uint32_t r18[26];
    volatile uint32_t CR5;    /* 0x80: R1MODE bit 8, 0 = range 1 boost */
} pwr_regs_t;
#define PWR SMA_REG(pwr_regs_t, SMA_BASE_PWR)
#define PWR_CR5_R1MODE (1UL << 8)
#define PWR_SR2_VOSF (1UL << 10)

/* ---- GPIO (RM0440 9.4) ---- */
typedef struct {
    volatile uint32_t MODER;   /* 0x00: 00 in, 01 out, 10 AF, 11 analog */
    volatile uint32_t OTYPER;  /* 0x04 */
    volatile uint32_t OSPEEDR; /* 0x08 */
    volatile uint32_t PUPDR;   /* 0x0C: 01 pull-up, 10 pull-down */
    volatile uint32_t IDR;     /* 0x10 */
    volatile uint32_t ODR;     /* 0x14 */
    volatile uint32_t BSRR;    /* 0x18: set bits 15:0, reset bits 31:16 */
    volatile uint32_t LCKR;    /* 0x1C */
    volatile uint32_t AFR[2];  /* 0x20, 0x24 */
    volatile uint32_t BRR;     /* 0x28 */
} gpio_regs_t;
#define GPIOA SMA_REG(gpio_regs_t, SMA_BASE_GPIOA)
#define GPIOB SMA_REG(gpio_regs_t, SMA_BASE_GPIOB)
#define GPIOC SMA_REG(gpio_regs_t, SMA_BASE_GPIOC)

/* ---- General-purpose timers TIM2..TIM4 (RM0440 29.5) ---- */
typedef struct {
    volatile uint32_t CR1;   /* 0x00: CEN bit 0, URS bit 2 */
    volatile uint32_t CR2;   /* 0x04: MMS[2:0] bits 6:4 (010 = update -> TRGO) */
    volatile uint32_t SMCR;  /* 0x08: SMS[2:0] bits 2:0, SMS[3] bit 16 */
    volatile uint32_t DIER;  /* 0x0C */
    volatile uint32_t SR;    /* 0x10 */
    volatile uint32_t EGR;   /* 0x14: UG bit 0 */
    volatile uint32_t CCMR1; /* 0x18: CC1S bits 1:0, IC1F 7:4, CC2S 9:8, IC2F 15:12 */
    volatile uint32_t CCMR2; /* 0x1C */
    volatile uint32_t CCER;  /* 0x20: CC1P bit 1, CC2P bit 5 */
    volatile uint32_t CNT;   /* 0x24 */
    volatile uint32_t PSC;   /* 0x28 */
    volatile uint32_t ARR;   /* 0x2C */
} tim_regs_t;
#define TIM2 SMA_REG(tim_regs_t, SMA_BASE_TIM2)
#define TIM4 SMA_REG(tim_regs_t, SMA_BASE_TIM4)
#define TIM_CR1_CEN (1UL << 0)
#define TIM_CR1_URS (1UL << 2)
#define TIM_CR2_MMS_UPDATE (2UL << 4)
#define TIM_SMCR_SMS_ENC3 3UL /* encoder mode 3: count on TI1 and TI2 edges */
#define TIM_EGR_UG (1UL << 0)

/* ---- ADC (RM0440 21.7) ---- */
typedef struct {
    volatile uint32_t ISR;    /* 0x00 */
    volatile uint32_t IER;    /* 0x04 */
    volatile uint32_t CR;     /* 0x08 */
    volatile uint32_t CFGR;   /* 0x0C */
    volatile uint32_t CFGR2;  /* 0x10 */
    volatile uint32_t SMPR1;  /* 0x14: SMPx bits 3x+2:3x, channels 0..9 */
    volatile uint32_t SMPR2;  /* 0x18: channels 10..18 */
    uint32_t r1c;
    volatile uint32_t TR1;    /* 0x20 */
    volatile uint32_t TR2;    /* 0x24 */
    volatile uint32_t TR3;    /* 0x28 */
    uint32_t r2c;
    volatile uint32_t SQR1;   /* 0x30 */
    volatile uint32_t SQR2;   /* 0x34 */
    volatile uint32_t SQR3;   /* 0x38 */
    volatile uint32_t SQR4;   /* 0x3C */
    volatile uint32_t DR;     /* 0x40 */
    uint32_t r44[2];
    volatile uint32_t JSQR;   /* 0x4C */
    uint32_t r50[4];
    volatile uint32_t OFR[4]; /* 0x60 */
    uint32_t r70[4];
    volatile uint32_t JDR[4]; /* 0x80 */
    uint32_t r90[4];
    volatile uint32_t AWD2CR; /* 0xA0 */
    volatile uint32_t AWD3CR; /* 0xA4 */
    uint32_t ra8[2];
    volatile uint32_t DIFSEL; /* 0xB0 */
    volatile uint32_t CALFACT;/* 0xB4 */
} adc_regs_t;
typedef struct {
    volatile uint32_t CSR;    /* 0x300 */
    uint32_t r304;
    volatile uint32_t CCR;    /* 0x308: CKMODE bits 17:16, PRESC 21:18 */
    volatile uint32_t CDR;    /* 0x30C */
} adc_common_regs_t;
#define ADC1 SMA_REG(adc_regs_t, SMA_BASE_ADC1)
#define ADC2 SMA_REG(adc_regs_t, SMA_BASE_ADC2)
#define ADC12_COMMON SMA_REG(adc_common_regs_t, SMA_BASE_ADC12_COMMON)
#define ADC_ISR_ADRDY (1UL << 0)
#define ADC_ISR_JEOC (1UL << 5)
#define ADC_ISR_JEOS (1UL << 6)
#define ADC_IER_JEOSIE (1UL << 6)
#define ADC_CR_ADEN (1UL << 0)
#define ADC_CR_ADDIS (1UL << 1)
#define ADC_CR_JADSTART (1UL << 3)
#define ADC_CR_ADVREGEN (1UL << 28)
#define ADC_CR_DEEPPWD (1UL << 29)
#define ADC_CR_ADCALDIF_SINGLE (1UL << 30) /* ADCALDIF: 0 = single-ended */
#define ADC_CR_ADCAL (1UL << 31)
#define ADC_CFGR_JQDIS (1UL << 31)
#define ADC_CFGR2_JOVSE (1UL << 1)
#define ADC_CFGR2_OVSR_Pos 2U  /* ratio 2^(OVSR+1): 011 = 16x */
#define ADC_CFGR2_OVSS_Pos 5U  /* right shift 0..8 */
#define ADC_JSQR_JL_Pos 0U     /* length - 1 */
#define ADC_JSQR_JEXTSEL_Pos 2U
#define ADC_JSQR_JEXTEN_Pos 7U /* 01 = rising edge */
#define ADC_JSQR_JSQ1_Pos 9U
#define ADC_JSQR_JSQ2_Pos 15U
#define ADC_CCR_CKMODE_Pos 16U /* 10 = HCLK/2 synchronous */

/* ---- DAC (RM0440 22.7) ---- */
typedef struct {
    volatile uint32_t CR;      /* 0x00: EN1 bit 0, EN2 bit 16 */
    volatile uint32_t SWTRGR;  /* 0x04 */
    volatile uint32_t DHR12R1; /* 0x08 */
    volatile uint32_t DHR12L1; /* 0x0C */
    volatile uint32_t DHR8R1;  /* 0x10 */
    volatile uint32_t DHR12R2; /* 0x14 */
    volatile uint32_t DHR12L2; /* 0x18 */
    volatile uint32_t DHR8R2;  /* 0x1C */
    volatile uint32_t DHR12RD; /* 0x20: ch1 bits 11:0, ch2 bits 27:16 */
    volatile uint32_t DHR12LD; /* 0x24 */
    volatile uint32_t DHR8RD;  /* 0x28 */
    volatile uint32_t DOR1;    /* 0x2C */
    volatile uint32_t DOR2;    /* 0x30 */
    volatile uint32_t SR;      /* 0x34 */
    volatile uint32_t CCR;     /* 0x38 */
    volatile uint32_t MCR;     /* 0x3C: MODE1 bits 2:0, MODE2 18:16, HFSEL 15:14 */
} dac_regs_t;
#define DAC1 SMA_REG(dac_regs_t, SMA_BASE_DAC1)
#define DAC_CR_EN1 (1UL << 0)
#define DAC_CR_EN2 (1UL << 16)
#define DAC_MCR_HFSEL_160 (2UL << 14) /* AHB above 160 MHz */

/* ---- IWDG (RM0440 41.4) ---- */
typedef struct {
    volatile uint32_t KR;   /* 0x00 */
    volatile uint32_t PR;   /* 0x04: /4 << PR */
    volatile uint32_t RLR;  /* 0x08: 12 bits */
    volatile uint32_t SR;   /* 0x0C: PVU 0, RVU 1, WVU 2 */
    volatile uint32_t WINR; /* 0x10 */
} iwdg_regs_t;
#define IWDG SMA_REG(iwdg_regs_t, SMA_BASE_IWDG)
#define IWDG_KEY_START 0xCCCCUL
#define IWDG_KEY_RELOAD 0xAAAAUL
#define IWDG_KEY_UNLOCK 0x5555UL

/* ---- FDCAN (RM0440 44.4) ---- */
typedef struct {
    volatile uint32_t CREL;  /* 0x00 */
    volatile uint32_t ENDN;  /* 0x04 */
    uint32_t r08;
    volatile uint32_t DBTP;  /* 0x0C */
    volatile uint32_t TEST;  /* 0x10 */
    volatile uint32_t RWD;   /* 0x14 */
    volatile uint32_t CCCR;  /* 0x18 */
    volatile uint32_t NBTP;  /* 0x1C */
    volatile uint32_t TSCC;  /* 0x20 */
    volatile uint32_t TSCV;  /* 0x24 */
    volatile uint32_t TOCC;  /* 0x28 */
    volatile uint32_t TOCV;  /* 0x2C */
    uint32_t r30[4];
    volatile uint32_t ECR;   /* 0x40 */
    volatile uint32_t PSR;   /* 0x44 */
    volatile uint32_t TDCR;  /* 0x48 */
    uint32_t r4c;
    volatile uint32_t IR;    /* 0x50 */
    volatile uint32_t IE;    /* 0x54 */
    volatile uint32_t ILS;   /* 0x58 */
    volatile uint32_t ILE;   /* 0x5C */
    uint32_t r60[8];
    volatile uint32_t RXGFC; /* 0x80 */
    volatile uint32_t XIDAM; /* 0x84 */
    volatile uint32_t HPMS;  /* 0x88 */
    uint32_t r8c;
    volatile uint32_t RXF0S; /* 0x90 */
    volatile uint32_t RXF0A; /* 0x94 */
    volatile uint32_t RXF1S; /* 0x98 */
    volatile uint32_t RXF1A; /* 0x9C */
    uint32_t ra0[8];
    volatile uint32_t TXBC;  /* 0xC0 */
    volatile uint32_t TXFQS; /* 0xC4 */
    volatile uint32_t TXBRP; /* 0xC8 */
    volatile uint32_t TXBAR; /* 0xCC */
    volatile uint32_t TXBCR; /* 0xD0 */
    volatile uint32_t TXBTO; /* 0xD4 */
    volatile uint32_t TXBCF; /* 0xD8 */
    volatile uint32_t TXBTIE;/* 0xDC */
    volatile uint32_t TXBCIE;/* 0xE0 */
    volatile uint32_t TXEFS; /* 0xE4 */
    volatile uint32_t TXEFA; /* 0xE8 */
} fdcan_regs_t;
typedef struct {
    volatile uint32_t CKDIV; /* 0x40006500 */
} fdcan_cfg_regs_t;
#define FDCAN1 SMA_REG(fdcan_regs_t, SMA_BASE_FDCAN1)
#define FDCAN_CFG SMA_REG(fdcan_cfg_regs_t, SMA_BASE_FDCAN_CFG)
#define SRAMCAN1 SMA_REG(volatile uint32_t, SMA_BASE_SRAMCAN)
#define FDCAN_CCCR_INIT (1UL << 0)
#define FDCAN_CCCR_CCE (1UL << 1)
#define FDCAN_CCCR_DAR (1UL << 6)
#define FDCAN_CCCR_FDOE (1UL << 8)
#define FDCAN_CCCR_BRSE (1UL << 9)
#define FDCAN_CCCR_PXHD (1UL << 12)
#define FDCAN_PSR_LEC_Msk 7UL
#define FDCAN_PSR_EP (1UL << 5)
#define FDCAN_PSR_EW (1UL << 6)
#define FDCAN_PSR_BO (1UL << 7)
#define FDCAN_IR_RF0N (1UL << 0)
#define FDCAN_IR_BO (1UL << 19)
#define FDCAN_IR_ALL 0x00FFFFFFUL /* RM0440 44.8 FDCAN_IR: flags in bits 23:0 */
#define FDCAN_RXGFC_LSS_Pos 16U
#define FDCAN_RXGFC_ANFS_Pos 4U   /* 10 = reject non-matching standard */
#define FDCAN_RXGFC_ANFE_Pos 2U
#define FDCAN_TXFQS_TFQPI_Pos 16U
#define FDCAN_TXFQS_TFQF (1UL << 21)
#define FDCAN_RXF0S_F0FL_Msk 0xFUL
#define FDCAN_RXF0S_F0GI_Pos 8U
/* Message RAM (44.3.3, figure 426): fixed layout, byte offsets from the
 * instance's SRAMCAN base, 0x350 bytes per instance. */
#define FDCAN_MRAM_FLSSA 0x000U /* 28 standard filters, 1 word each */
#define FDCAN_MRAM_FLESA 0x070U /* 8 extended filters, 2 words each */
#define FDCAN_MRAM_RF0SA 0x0B0U /* RX FIFO 0: 3 elements x 18 words */
#define FDCAN_MRAM_RF1SA 0x188U /* RX FIFO 1: 3 x 18 words */
#define FDCAN_MRAM_TEFSA 0x260U /* TX event FIFO: 3 x 2 words */
#define FDCAN_MRAM_TBSA 0x278U  /* TX buffers: 3 x 18 words */
#define FDCAN_MRAM_SIZE 0x350U
#define FDCAN_MRAM_ELEM_WORDS 18U /* 2 header words + 64 data bytes */
/* TX/RX element header (44.3.4 tables 402, 403). */
#define FDCAN_E0_XTD (1UL << 30)
#define FDCAN_E0_RTR (1UL << 29)
#define FDCAN_E0_STDID_Pos 18U
#define FDCAN_E1_FDF (1UL << 21)
#define FDCAN_E1_BRS (1UL << 20)
#define FDCAN_E1_DLC_Pos 16U
/* Standard filter element (table 405): SFT 31:30 (10 classic mask),
 * SFEC 29:27 (001 store in FIFO 0), SFID1 26:16, SFID2 10:0. */
#define FDCAN_SFT_CLASSIC (2UL << 30)
#define FDCAN_SFEC_FIFO0 (1UL << 27)

/* ---- Cortex-M4 core peripherals (ARMv7-M ARM) ---- */
typedef struct {
    volatile uint32_t CPUID;  /* 0xD00 */
    volatile uint32_t ICSR;   /* 0xD04 */
    volatile uint32_t VTOR;   /* 0xD08 */
    volatile uint32_t AIRCR;  /* 0xD0C: VECTKEY 0x05FA << 16, SYSRESETREQ bit 2 */
    volatile uint32_t SCR;    /* 0xD10 */
    volatile uint32_t CCR;    /* 0xD14 */
    volatile uint32_t SHPR[3];/* 0xD18 */
    volatile uint32_t SHCSR;  /* 0xD24 */
    volatile uint32_t CFSR;   /* 0xD28 */
    volatile uint32_t HFSR;   /* 0xD2C */
    volatile uint32_t DFSR;   /* 0xD30 */
    volatile uint32_t MMFAR;  /* 0xD34 */
    volatile uint32_t BFAR;   /* 0xD38 */
    volatile uint32_t AFSR;   /* 0xD3C */
    uint32_t rd40[18];
    volatile uint32_t CPACR;  /* 0xD88: CP10, CP11 full access = bits 23:20 */
} scb_regs_t;
#define SCB SMA_REG(scb_regs_t, SMA_BASE_SCB)
#define SCB_CPACR_CP10_CP11_FULL (0xFUL << 20)
#define SCB_AIRCR_VECTKEY (0x05FAUL << 16)
#define SCB_AIRCR_SYSRESETREQ (1UL << 2)
typedef struct {
    volatile uint32_t ISER[8]; /* 0xE100 */
    uint32_t r120[24];
    volatile uint32_t ICER[8]; /* 0xE180 */
    uint32_t r1a0[24];
    volatile uint32_t ISPR[8]; /* 0xE200 */
    uint32_t r220[24];
    volatile uint32_t ICPR[8]; /* 0xE280 */
    uint32_t r2a0[24];
    volatile uint32_t IABR[8]; /* 0xE300 */
    uint32_t r320[56];
    volatile uint8_t IPR[240]; /* 0xE400: STM32G4 uses the top 4 bits */
} nvic_regs_t;
#define NVIC SMA_REG(nvic_regs_t, SMA_BASE_NVIC)
typedef struct {
    volatile uint32_t CTRL;   /* 0x1000: CYCCNTENA bit 0 */
    volatile uint32_t CYCCNT; /* 0x1004 */
} dwt_regs_t;
#define DWT SMA_REG(dwt_regs_t, SMA_BASE_DWT)
#define DWT_CTRL_CYCCNTENA (1UL << 0) /* ARMv7-M ARM C1.8.7 */
#define DEMCR (*SMA_REG(volatile uint32_t, SMA_BASE_DEMCR))
#define DEMCR_TRCENA (1UL << 24)

/* STM32G474 interrupt numbers (RM0440 table 97). */
#define IRQN_ADC1_2 18U
#define IRQN_FDCAN1_IT0 21U
#define IRQN_TIM4 30U

/* Layout checks against RM0440's offsets. */
_Static_assert(offsetof(rcc_regs_t, CCIPR) == 0x88, "RCC_CCIPR");
_Static_assert(offsetof(rcc_regs_t, CSR) == 0x94, "RCC_CSR");
_Static_assert(offsetof(rcc_regs_t, APB1ENR1) == 0x58, "RCC_APB1ENR1");
_Static_assert(offsetof(pwr_regs_t, CR5) == 0x80, "PWR_CR5");
_Static_assert(offsetof(adc_regs_t, JSQR) == 0x4C, "ADC_JSQR");
_Static_assert(offsetof(adc_regs_t, JDR) == 0x80, "ADC_JDR1");
_Static_assert(offsetof(adc_regs_t, DIFSEL) == 0xB0, "ADC_DIFSEL");
_Static_assert(offsetof(dac_regs_t, MCR) == 0x3C, "DAC_MCR");
_Static_assert(offsetof(fdcan_regs_t, RXGFC) == 0x80, "FDCAN_RXGFC");
_Static_assert(offsetof(fdcan_regs_t, TXBC) == 0xC0, "FDCAN_TXBC");
_Static_assert(offsetof(fdcan_regs_t, TXEFA) == 0xE8, "FDCAN_TXEFA");
_Static_assert(offsetof(scb_regs_t, CPACR) == 0x88, "SCB_CPACR");
_Static_assert(offsetof(nvic_regs_t, IPR) == 0x300, "NVIC_IPR");
_Static_assert(offsetof(nvic_regs_t, ICPR) == 0x180U, "NVIC_ICPR0 (ARMv7-M ARM B3.4.7)");
_Static_assert(offsetof(tim_regs_t, SR) == 0x10U, "TIMx_SR");
_Static_assert(offsetof(tim_regs_t, ARR) == 0x2C, "TIMx_ARR");

#endif
